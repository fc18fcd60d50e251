"""set_thresholds.py: a copy with other per-frame thresholds and the same tensors; bad values are refused."""
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "reference"))
sys.path.insert(0, os.path.join(HERE, ".."))

import torch  # noqa: E402

from esam_ref import weights  # noqa: E402
from esam_ref.model import ESAM  # noqa: E402
from esam_train.presets import make_config  # noqa: E402

TOOL = os.path.join(HERE, "..", "set_thresholds.py")


class SetThresholdsTest(unittest.TestCase):
    def test_copy_and_refusals(self):
        with tempfile.TemporaryDirectory() as tmp:
            src, dst = os.path.join(tmp, "a.safetensors"), os.path.join(tmp, "b.safetensors")
            torch.manual_seed(0)
            cfg = make_config("micro")
            model = ESAM(cfg)
            weights.save(src, cfg, model.state_dict())
            run = lambda *args: subprocess.run([sys.executable, TOOL, *args], stdout=subprocess.PIPE,
                                               stderr=subprocess.STDOUT, text=True)
            res = run(src, dst, "--inst-score-thr", "0.2", "--topk-insts", "40")
            self.assertEqual(res.returncode, 0, res.stdout)
            copy = weights.load(dst)
            self.assertAlmostEqual(copy.cfg.inst_score_thr, 0.2)
            self.assertEqual(copy.cfg.topk_insts, 40)
            self.assertEqual(copy.cfg.sp_score_thr, cfg.sp_score_thr)
            for k, v in model.state_dict().items():
                self.assertTrue(torch.equal(v, copy.state_dict()[k]), k)
            for args, message in (((src, dst), "nothing to change"), ((src, src, "--inst-score-thr", "0.2"), "new file"),
                                  ((src, dst, "--inst-score-thr", "nan"), "[0, 1)"),
                                  ((src, dst, "--topk-insts", "0"), ">= 1"),
                                  ((os.path.join(tmp, "none"), dst, "--npoint-thr", "5"), "no such file")):
                res = run(*args)
                self.assertNotEqual(res.returncode, 0, args)
                self.assertIn(message, res.stdout, args)


if __name__ == "__main__":
    unittest.main()
