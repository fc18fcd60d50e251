"""Tests of the esam_vk Python module against the `esam` tool (fixtures in conftest.py)."""
import json
import pathlib
import re
import subprocess
import sys
import threading

import numpy as np
import pytest

import esam_vk
from conftest import LEARNED_FRAMES, SYNTH_FRAMES, WEIGHTS, push_all, read_run


# --- helpers -------------------------------------------------------------------------------------------

def assert_instances_match_run(inst, run_dir):
    """inst (Session.instances()) equals the run directory's instances.json and instance_points.bin."""
    doc, lists, _ = read_run(run_dir)
    js = doc["instances"]
    assert len(inst["ids"]) == len(js) > 0
    np.testing.assert_array_equal(inst["ids"], np.array([j["id"] for j in js], dtype=np.uint32))
    # Scores are float32 written through a double: exact.
    np.testing.assert_array_equal(inst["scores"], np.array([j["score"] for j in js], dtype=np.float32))
    np.testing.assert_array_equal(inst["labels"], np.array([j["label"] for j in js], dtype=np.int32))
    # Instance.box is "the axis-aligned box of its map points": instances.json's "aabb".
    np.testing.assert_array_equal(inst["boxes"], np.array([j["aabb"] for j in js], dtype=np.float32))
    np.testing.assert_array_equal(inst["first_frame"], np.array([j["first_frame"] for j in js], dtype=np.uint32))
    np.testing.assert_array_equal(inst["last_frame"], np.array([j["last_frame"] for j in js], dtype=np.uint32))
    np.testing.assert_array_equal(inst["model_order"], np.array([j["model_order"] for j in js], dtype=np.uint32))
    assert len(inst["points"]) == len(lists)
    for got, want in zip(inst["points"], lists):
        np.testing.assert_array_equal(got, want)


def assert_scene_matches_run(scene, run_dir):
    _, _, points = read_run(run_dir)
    np.testing.assert_array_equal(scene["xyz"], points[:, :3])
    # points.bin holds the mean colour as float; the map's is uint8.
    assert np.abs(scene["rgb"].astype(np.float32) - points[:, 3:]).max() <= 1.0


def assert_same_instances(a, b):
    assert a.keys() == b.keys()
    for key in a:
        if key == "points":
            assert len(a[key]) == len(b[key])
            for x, y in zip(a[key], b[key]):
                np.testing.assert_array_equal(x, y)
        else:
            np.testing.assert_array_equal(a[key], b[key])


def assert_same_scene(a, b):
    for key in ("xyz", "rgb", "instance"):
        np.testing.assert_array_equal(a[key], b[key])


@pytest.fixture(scope="module")
def rec(synth, masks_dir):
    return esam_vk.Recording(synth, masks=masks_dir)


@pytest.fixture(scope="module")
def geometric_session(rec):
    """A session with every frame of the scene pushed through the numpy path."""
    s = esam_vk.Session()
    reports = push_all(s, rec)
    return s, reports


# --- 5. module basics ----------------------------------------------------------------------------------

def test_version_and_devices():
    assert isinstance(esam_vk.__version__, str)
    assert re.fullmatch(r"\d+\.\d+\.\d+", esam_vk.__version__)
    assert issubclass(esam_vk.Error, RuntimeError)
    devices = esam_vk.list_devices()
    assert len(devices) >= 1
    for d in devices:
        assert isinstance(d.name, str) and d.name
        assert d.name in repr(d)
    assert sum(d.selected for d in devices) == 1
    dev = esam_vk.Device()
    assert dev.info.name in [d.name for d in devices]
    assert esam_vk.Device(device=str(dev.info.index)).info.name == dev.info.name
    with pytest.raises(esam_vk.Error):
        esam_vk.Device(device="no-such-device-xyz")
    # A session given a device reports it; one that needs none (the geometric baseline) has none.
    assert esam_vk.Session(device=dev).device_name == dev.info.name
    assert esam_vk.Session().device_name == ""


def test_docstrings():
    for obj in (esam_vk, esam_vk.Session, esam_vk.Session.push, esam_vk.Session.instances, esam_vk.Recording,
                esam_vk.RecordedFrame, esam_vk.FrameReport, esam_vk.Device, esam_vk.list_devices, esam_vk.Error):
        assert obj.__doc__ and len(obj.__doc__) > 20, obj


# --- recordings ------------------------------------------------------------------------------------------

def test_recording(synth, masks_dir, rec):
    assert len(rec) == SYNTH_FRAMES
    assert rec.format == "esam" and rec.has_images
    assert rec.scene == synth.name
    assert isinstance(rec.warnings, list)
    names = [f.name for f in rec]
    assert len(names) == SYNTH_FRAMES and names[0] == rec.frame_name(0)
    f = rec[0]
    h, w = f.height, f.width
    assert (w, h) == (320, 240)
    assert f.rgb.dtype == np.uint8 and f.rgb.shape == (h, w, 3) and f.rgb.flags.c_contiguous
    assert f.depth.dtype == np.uint16 and f.depth.shape == (h, w)
    assert f.K.dtype == np.float64 and f.K.shape == (3, 3) and f.K[2, 2] == 1 and f.K[0, 0] > 0
    np.testing.assert_array_equal(f.K, rec.intrinsics)
    assert f.pose.dtype == np.float64 and f.pose.shape == (4, 4)
    np.testing.assert_array_equal(f.pose[3], [0, 0, 0, 1])
    assert f.masks.dtype == np.uint8 and f.masks.shape == (f.num_masks, h, w) and f.num_masks > 0
    assert f.depth_scale == pytest.approx(1e-3)
    assert rec[-1].name == rec[len(rec) - 1].name == rec.frame(-1).name
    with pytest.raises(IndexError):
        rec[len(rec)]
    # The arrays are views of the frame's buffers that keep the frame alive.
    assert f.depth.base is f and f.rgb.base is f and f.masks.base is f
    depth = rec[1].depth
    assert depth.sum() > 0
    # Options: every / max_frames, and os.PathLike paths; no masks folder → masks None.
    assert len(esam_vk.Recording(str(synth), every=2)) == SYNTH_FRAMES // 2
    assert len(esam_vk.Recording(pathlib.Path(synth), max_frames=2)) == 2
    assert esam_vk.Recording(synth)[0].masks is None
    with pytest.raises(ValueError, match="every"):
        esam_vk.Recording(synth, every=0)


def test_recording_errors(tmp_path):
    missing = tmp_path / "no_such_recording"
    with pytest.raises(esam_vk.Error, match="no_such_recording"):
        esam_vk.Recording(missing)
    with pytest.raises(TypeError, match="path"):
        esam_vk.Recording(42)


# --- 1. the geometric baseline equals `esam run` ---------------------------------------------------------

def test_geometric_equals_esam_run(geometric_session, geometric_run, tmp_path):
    s, reports = geometric_session
    assert len(reports) == SYNTH_FRAMES and not any(r.skipped for r in reports)
    assert s.frames_pushed == s.frames_merged == SYNTH_FRAMES
    assert "geometric" in s.segmenter
    inst = s.instances()
    assert inst["ids"].dtype == np.uint32 and inst["scores"].dtype == np.float32
    assert inst["labels"].dtype == np.int32 and inst["boxes"].dtype == np.float32
    assert inst["boxes"].shape == (len(inst["ids"]), 6)
    assert all(p.dtype == np.uint32 for p in inst["points"])
    # The point lists and the map are the library's buffers handed over (capsule-owned, not copied).
    assert type(inst["points"][0].base).__name__ == "PyCapsule"
    assert reports[-1].instances == len(inst["ids"])
    assert_instances_match_run(inst, geometric_run)

    scene = s.scene()
    assert scene["xyz"].dtype == np.float32 and scene["rgb"].dtype == np.uint8 and scene["instance"].dtype == np.int64
    assert scene["xyz"].shape == (len(scene["instance"]), 3) == scene["rgb"].shape
    assert reports[-1].map_points == len(scene["xyz"])
    assert all(type(scene[k].base).__name__ == "PyCapsule" for k in ("xyz", "rgb", "instance"))
    assert_scene_matches_run(scene, geometric_run)
    # Each point's instance: the best-scoring (first listed) instance containing it, -1 for none.
    owner = np.full(len(scene["xyz"]), -1, dtype=np.int64)
    for i in reversed(range(len(inst["ids"]))):
        owner[inst["points"][i]] = inst["ids"][i]
    np.testing.assert_array_equal(scene["instance"], owner)

    out = tmp_path / "out"
    s.write(out)  # os.PathLike
    assert json.loads((out / "instances.json").read_text()) == json.loads((geometric_run / "instances.json").read_text())
    for name in ("points.bin", "instance_points.bin"):
        assert (out / name).read_bytes() == (geometric_run / name).read_bytes(), name
    for name in ("instances.ply", "render.png", "summary.json"):
        assert (out / name).stat().st_size > 0, name


def test_reports(geometric_session):
    _, reports = geometric_session
    r = reports[0]
    assert r.index == 0 and not r.skipped and r.skip_reason == ""
    assert r.points > 0 and r.masks > 0 and r.superpoints > 0 and r.added == r.frame_instances
    assert r.matched + r.added == r.frame_instances
    assert isinstance(r.stages, list) and r.stages and all(isinstance(n, str) and ms >= 0 for n, ms in r.stages)
    assert r.total_ms >= 0 and isinstance(r.notices, list)
    assert "points" in str(r) and repr(r).startswith("<FrameReport")
    assert [r.index for r in reports] == list(range(SYNTH_FRAMES))


# --- 2. the learned model equals `esam run --weights` ----------------------------------------------------

def test_learned_equals_esam_run(synth, masks_dir, learned_run, tmp_path):
    rec = esam_vk.Recording(synth, masks=masks_dir, max_frames=LEARNED_FRAMES)
    s = esam_vk.Session(weights=WEIGHTS)
    assert "learned" in s.segmenter and s.device_name
    reports = push_all(s, rec)
    assert len(reports) == LEARNED_FRAMES and not any(r.skipped for r in reports)
    assert_instances_match_run(s.instances(), learned_run)
    assert_scene_matches_run(s.scene(), learned_run)
    s.write(tmp_path)
    assert json.loads((tmp_path / "instances.json").read_text()) == json.loads((learned_run / "instances.json").read_text())


# --- 3. push_recording equals the numpy path -------------------------------------------------------------

def test_push_recording_equals_numpy(rec, geometric_session, geometric_run):
    s_np, reports_np = geometric_session
    s = esam_vk.Session()
    reports = [s.push_recording(rec, i) for i in range(len(rec))]
    assert [(r.points, r.masks, r.superpoints, r.instances, r.map_points) for r in reports] == \
           [(r.points, r.masks, r.superpoints, r.instances, r.map_points) for r in reports_np]
    assert_same_instances(s.instances(), s_np.instances())
    assert_same_scene(s.scene(), s_np.scene())
    with pytest.raises(IndexError):
        s.push_recording(rec, len(rec))


# --- 6. determinism --------------------------------------------------------------------------------------

def test_determinism(rec, geometric_session):
    s_first, _ = geometric_session
    s = esam_vk.Session()
    push_all(s, rec)
    assert_same_instances(s.instances(), s_first.instances())
    assert_same_scene(s.scene(), s_first.scene())


def test_reset(rec):
    s = esam_vk.Session()
    push_all(s, rec)
    s.reset()
    assert len(s.instances()["ids"]) == 0 and len(s.scene()["xyz"]) == 0
    push_all(s, rec)
    fresh = esam_vk.Session()
    push_all(fresh, rec)
    assert_same_instances(s.instances(), fresh.instances())


def test_threads_with_gil_released(rec, geometric_session):
    """Two sessions pushing in two threads give what one session gives alone."""
    s_first, _ = geometric_session
    frames = [rec[i] for i in range(len(rec))]
    sessions = [esam_vk.Session(), esam_vk.Session()]

    def work(s):
        for f in frames:
            s.push(f.rgb, f.depth, f.K, f.pose, masks=f.masks, depth_scale=f.depth_scale)

    threads = [threading.Thread(target=work, args=(s,)) for s in sessions]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for s in sessions:
        assert_same_instances(s.instances(), s_first.instances())


# --- array forms -----------------------------------------------------------------------------------------

def first_frames(rec, n=2):
    return [rec[i] for i in range(n)]


def run_frames(frames, transform=lambda f: {}):
    s = esam_vk.Session()
    for f in frames:
        args = dict(rgb=f.rgb, depth=f.depth, K=f.K, pose=f.pose, masks=f.masks, depth_scale=f.depth_scale)
        args.update(transform(f))
        s.push(**args)
    return s.instances()


def test_array_forms_give_the_same_result(rec):
    frames = first_frames(rec)
    want = run_frames(frames)
    # Non-contiguous arrays (copied), bool masks, (fx, fy, cx, cy) and nested-list K / pose.
    assert_same_instances(want, run_frames(frames, lambda f: {"depth": np.asfortranarray(f.depth)}))
    assert_same_instances(want, run_frames(frames, lambda f: {
        "rgb": np.concatenate([f.rgb, np.zeros_like(f.rgb[..., :1])], axis=2)[..., :3]}))
    assert_same_instances(want, run_frames(frames, lambda f: {"masks": f.masks.astype(bool)}))
    assert_same_instances(want, run_frames(frames, lambda f: {
        "K": (f.K[0, 0], f.K[1, 1], f.K[0, 2], f.K[1, 2]), "pose": f.pose.tolist()}))


def test_label_image_masks(rec):
    f = rec[0]
    labels = np.zeros(f.depth.shape, dtype=np.int32)
    for k in range(f.num_masks):
        labels[f.masks[k] != 0] = k + 1
    s = esam_vk.Session()
    r = s.push(f.rgb, f.depth, f.K, f.pose, masks=labels)
    assert not r.skipped and 0 < r.masks <= f.num_masks


def test_own_masks_and_no_colour(rec):
    f = rec[0]
    s = esam_vk.Session()
    assert s.mask_source
    r = s.push(f.rgb, f.depth, f.K, f.pose)  # the built-in segmenter
    assert not r.skipped and r.masks > 0
    r = s.push(None, f.depth, f.K, f.pose, name="grey")
    assert not r.skipped and r.name == "grey"


def test_colour_resized(rec):
    f = rec[0]
    big = np.repeat(np.repeat(f.rgb, 2, axis=0), 2, axis=1)
    r = esam_vk.Session().push(big, f.depth, f.K, f.pose, masks=f.masks)
    assert not r.skipped and r.notices


# --- 4. bad inputs -----------------------------------------------------------------------------------------

def test_missing_weights(tmp_path):
    path = tmp_path / "missing-weights.safetensors"
    with pytest.raises(esam_vk.Error, match="missing-weights.safetensors"):
        esam_vk.Session(weights=path)


def test_corrupt_weights(tmp_path):
    path = tmp_path / "corrupt.safetensors"
    path.write_bytes(np.random.default_rng(1).integers(0, 256, 4096, dtype=np.uint8).tobytes())
    with pytest.raises(esam_vk.Error, match="corrupt.safetensors"):
        esam_vk.Session(weights=path)
    s = esam_vk.Session()
    with pytest.raises(esam_vk.Error):
        s.load_weights(path)
    assert "geometric" in s.segmenter  # unchanged


def test_bad_session_arguments(tmp_path):
    with pytest.raises(esam_vk.Error, match="bogus"):
        esam_vk.Session(masks="bogus")
    with pytest.raises(esam_vk.Error, match="bogus"):
        esam_vk.Session(merge="bogus")
    with pytest.raises(ValueError, match="points"):
        esam_vk.Session(points=0)
    with pytest.raises(TypeError, match="weights"):
        esam_vk.Session(weights=3)
    with pytest.raises(ValueError, match="seed"):
        esam_vk.Session(seed=-1)
    with pytest.raises(esam_vk.Error):
        esam_vk.Session().write(tmp_path / "nothing_merged")  # nothing merged yet


def _bad_cases(f):
    h, w = f.depth.shape
    return [
        ("depth", {"depth": f.depth.astype(np.float32)}, TypeError, r"depth must be a uint16 array of shape \(H, W\), got float32 \(240, 320\)"),
        ("depth", {"depth": f.depth.astype(np.int32)}, TypeError, "depth.*int32"),
        ("depth", {"depth": f.depth[None]}, ValueError, r"depth.*\(1, 240, 320\)"),
        ("depth", {"depth": None}, TypeError, "depth.*None"),
        ("depth", {"depth": "x"}, TypeError, "depth.*got str"),
        ("depth", {"depth": f.depth.tolist()}, TypeError, r"depth.*got int64 \(240, 320\)"),
        ("rgb", {"rgb": f.rgb.astype(np.float32)}, TypeError, "rgb.*uint8.*float32"),
        ("rgb", {"rgb": f.rgb[..., 0]}, ValueError, r"rgb.*\(H, W, 3\).*\(240, 320\)"),
        ("rgb", {"rgb": np.zeros((h, w, 4), np.uint8)}, ValueError, "rgb"),
        ("masks", {"masks": f.masks.astype(np.int64)}, TypeError, "masks.*uint8 or bool.*int64"),
        ("masks", {"masks": np.zeros((h, w), np.int64)}, TypeError, "masks.*int32.*int64"),
        ("masks", {"masks": f.masks[:, ::2, ::2].copy()}, ValueError, r"masks.*depth's size \(240, 320\)"),
        ("masks", {"masks": np.zeros((h, w // 2), np.int32)}, ValueError, "masks.*depth's size"),
        ("masks", {"masks": np.zeros(h * w, np.uint8)}, ValueError, "masks"),
        ("masks", {"masks": "labels.png"}, TypeError, "masks.*got str"),
        ("K", {"K": np.eye(2)}, ValueError, r"K must be a 3x3 matrix or a sequence \(fx, fy, cx, cy\), got shape \(2, 2\)"),
        ("K", {"K": "fx"}, TypeError, "K"),
        ("K", {"K": None}, TypeError, "K"),
        ("pose", {"pose": np.eye(4)[:3]}, ValueError, r"pose must be a 4x4.*\(3, 4\)"),
        ("pose", {"pose": None}, TypeError, "pose"),
    ]


def test_bad_arrays(rec):
    f = rec[0]
    s = esam_vk.Session()
    base = dict(rgb=f.rgb, depth=f.depth, K=f.K, pose=f.pose, masks=f.masks)
    for arg, change, exc, pattern in _bad_cases(f):
        with pytest.raises(exc, match=pattern):
            s.push(**{**base, **change})
    assert s.frames_pushed == 0  # refused before reaching the library


def test_library_refusals(rec):
    f = rec[0]
    s = esam_vk.Session()
    base = dict(rgb=f.rgb, depth=f.depth, K=f.K, pose=f.pose, masks=f.masks)
    bad_k = f.K.copy()
    bad_k[0, 0] = 0
    for change in ({"K": bad_k}, {"depth_scale": 0.0}, {"rgb": np.zeros((100, 100, 3), np.uint8)}):
        with pytest.raises(esam_vk.Error):
            s.push(**{**base, **change})


def test_nan_pose_is_skipped(rec):
    f = rec[0]
    s = esam_vk.Session()
    pose = f.pose.copy()
    pose[0, 3] = np.nan
    r = s.push(f.rgb, f.depth, f.K, pose, masks=f.masks)
    assert r.skipped and "pose" in r.skip_reason.lower()
    assert s.frames_merged == 0 and len(s.instances()["ids"]) == 0
    r = s.push(f.rgb, f.depth, f.K, f.pose, masks=f.masks)
    assert not r.skipped and s.frames_merged == 1


# --- the example script ----------------------------------------------------------------------------------

def test_example_script(synth, masks_dir, tmp_path):
    script = pathlib.Path(__file__).resolve().parents[2] / "examples" / "python" / "stream_recording.py"
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, str(script), str(synth), "--masks", str(masks_dir), "--max-frames", "2",
                           "--out", str(out), "--no-show"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert proc.returncode == 0, proc.stdout
    assert "instances" in proc.stdout and (out / "instances.json").exists()
    bad = subprocess.run([sys.executable, str(script), str(tmp_path / "missing")], stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    assert bad.returncode != 0 and "missing" in bad.stdout
