"""Fixtures of the esam_vk module tests: a small synthetic scene made once per session with the `esam`
tool ($ESAM_TOOL), and `esam run` outputs to compare the module against.

ctest (host/python/CMakeLists.txt) sets PYTHONPATH to the build tree's python/ folder, ESAM_TOOL,
ESAM_SOURCE_DIR and ESAM_SAM_WEIGHTS= (SAM off). By hand:

    PYTHONPATH=build/python ESAM_TOOL=build/esam /usr/bin/python3 -m pytest -q tests/python
"""
import json
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("ESAM_SOURCE_DIR") or pathlib.Path(__file__).resolve().parents[2])
WEIGHTS = SOURCE_DIR / "models" / "esam-small.safetensors"
SYNTH_FRAMES = 6
LEARNED_FRAMES = 3


def _tool():
    tool = os.environ.get("ESAM_TOOL") or shutil.which("esam")
    if not tool or not os.path.exists(tool):
        pytest.fail("set ESAM_TOOL to the `esam` command-line tool (build/esam)")
    return tool


def esam(*args):
    """Runs the esam tool; fails the test with its output on a non-zero exit."""
    cmd = [_tool(), *map(str, args)]
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if proc.returncode != 0:
        pytest.fail(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stdout}")
    return proc.stdout


def read_run(run_dir):
    """A run directory (docs/formats.md, "A run directory"): instances.json, its point lists from
    instance_points.bin, and points.bin as a float32 (P, 6) array."""
    run_dir = pathlib.Path(run_dir)
    doc = json.loads((run_dir / "instances.json").read_text())
    flat = np.fromfile(run_dir / doc["instance_points_file"], dtype="<u4")
    points = np.fromfile(run_dir / doc["points_file"], dtype="<f4").reshape(-1, 6)
    assert doc["format"] == "esam-vk-instances" and doc["version"] == 1
    assert doc["num_points"] == len(points)
    lists = [flat[j["offset"]:j["offset"] + j["num_points"]] for j in doc["instances"]]
    return doc, lists, points


def push_all(session, rec):
    """Pushes every frame of `rec` through the numpy path; returns the reports."""
    reports = []
    for f in rec:
        reports.append(session.push(f.rgb, f.depth, f.K, f.pose, masks=f.masks, depth_scale=f.depth_scale))
    return reports


@pytest.fixture(scope="session")
def synth(tmp_path_factory):
    """A 6-frame synthetic scene (320x240) with fake-SAM masks in masks/sam-like."""
    out = tmp_path_factory.mktemp("synth") / "scene"
    esam("synth", "--out", out, "--seed", 5, "--preset", "small", "--frames", SYNTH_FRAMES)
    return out


@pytest.fixture(scope="session")
def masks_dir(synth):
    return synth / "masks" / "sam-like"


@pytest.fixture(scope="session")
def geometric_run(synth, masks_dir, tmp_path_factory):
    """`esam run` on the scene: the geometric baseline with the sam-like masks."""
    out = tmp_path_factory.mktemp("run_geometric")
    esam("run", synth, "--masks", masks_dir, "--out", out)
    return out


@pytest.fixture(scope="session")
def learned_run(synth, masks_dir, tmp_path_factory):
    """`esam run --weights models/esam-small.safetensors` on the first 3 frames."""
    if not WEIGHTS.exists():
        pytest.skip(f"{WEIGHTS} is missing")
    out = tmp_path_factory.mktemp("run_learned")
    esam("run", synth, "--masks", masks_dir, "--weights", WEIGHTS, "--max-frames", LEARNED_FRAMES, "--out", out)
    return out
