"""train.py end to end on a tiny fabricated scene: both stages run, the log, checkpoint and weights are written,
--resume continues instead of restarting, and the weights load through the reference's reader."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "reference"))

import numpy as np  # noqa: E402

from esam_ref import synthetic, weights  # noqa: E402


def fake_scene(path, seed):
    frames = synthetic.make_frames(seed, 3, 1500)
    pts = np.stack([f[0] for f in frames])
    sps = np.stack([f[1] for f in frames])
    inst = np.where(sps % 3 == 0, 0, 1 + sps % 4).astype(np.int16)   # a few "instances", some stuff
    sem = np.where(inst == 0, 1, 4 + inst).astype(np.uint8)
    np.savez(path, points=pts, superpoints=sps, instance=inst, semantic=sem, frames=np.array(["0", "1", "2"]),
             stuff=np.array([1, 2, 3], np.int32), settings=np.array("{}"))


class TrainSmokeTest(unittest.TestCase):
    def test_two_stages_and_resume(self):
        with tempfile.TemporaryDirectory() as tmp:
            fake_scene(os.path.join(tmp, "1.npz"), 1)
            fake_scene(os.path.join(tmp, "2.npz"), 2)
            out = os.path.join(tmp, "run")
            cmd = [sys.executable, os.path.join(HERE, "..", "train.py"), "--data", tmp, "--train-seeds", "1",
                   "--val-seeds", "2", "--out", out, "--preset", "micro", "--steps1", "3", "--steps2", "1",
                   "--clip", "2", "--augment", "--threads", "1", "--log-every", "1", "--val-every", "3", "--checkpoint-every", "1",
                   "--score-target", "iou-coverage"]
            res = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            self.assertEqual(res.returncode, 0, res.stdout)
            rows = [json.loads(line) for line in open(os.path.join(out, "log.jsonl"))]
            self.assertEqual([(r["stage"], r["step"]) for r in rows], [(1, 1), (1, 2), (1, 3), (2, 1)])
            self.assertIn("val_loss", rows[2])
            self.assertIn("box", rows[3])
            self.assertTrue(all(np.isfinite(r["loss"]) for r in rows))
            model = weights.load(os.path.join(out, "weights.safetensors"))
            self.assertEqual(model.cfg.variant, "esam-e-micro")
            # resuming a finished run trains nothing more
            res = subprocess.run(cmd + ["--resume"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            self.assertEqual(res.returncode, 0, res.stdout)
            self.assertIn("resumed at stage 3", res.stdout)
            self.assertEqual(len(open(os.path.join(out, "log.jsonl")).readlines()), 4)

    def test_stage2_merge_head_only(self):
        """--stage2-train merge-head changes the merge head and nothing else (against a run that trains nothing)."""
        with tempfile.TemporaryDirectory() as tmp:
            fake_scene(os.path.join(tmp, "1.npz"), 1)
            base = [sys.executable, os.path.join(HERE, "..", "train.py"), "--data", tmp, "--train-seeds", "1",
                    "--preset", "micro", "--steps1", "0", "--clip", "3", "--threads", "1", "--warmup2", "0",
                    "--lr2", "1e-2"]
            runs = {}
            for name, extra in (("untrained", ["--steps2", "0"]),
                                ("merge_head", ["--steps2", "2", "--stage2-train", "merge-head"])):
                out = os.path.join(tmp, name)
                res = subprocess.run(base + ["--out", out] + extra, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True)
                self.assertEqual(res.returncode, 0, res.stdout)
                runs[name] = weights.load(os.path.join(out, "weights.safetensors")).state_dict()
            changed = {k for k, v in runs["untrained"].items() if not np.array_equal(v.numpy(), runs["merge_head"][k].numpy())}
            self.assertTrue(changed, "the merge head did not learn")
            self.assertTrue(all(k.startswith("merge_head.") for k in changed), sorted(changed))

    def test_overlapping_seeds_are_refused(self):
        with tempfile.TemporaryDirectory() as tmp:
            fake_scene(os.path.join(tmp, "1.npz"), 1)
            res = subprocess.run([sys.executable, os.path.join(HERE, "..", "train.py"), "--data", tmp, "--train-seeds",
                                  "1", "--val-seeds", "1", "--out", os.path.join(tmp, "run")],
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            self.assertNotEqual(res.returncode, 0)
            self.assertIn("overlap", res.stdout)


if __name__ == "__main__":
    unittest.main()
