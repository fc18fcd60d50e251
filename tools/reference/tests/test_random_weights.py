"""Random weights: official layout, non-trivial BatchNorm statistics, determinism, and a BN merge head."""
import dataclasses
import os
import tempfile
import unittest

import numpy as np
import torch

from esam_ref import config, random_init, synthetic, weights


class RandomWeightsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        torch.set_num_threads(1)
        # The tiny sizes with the ESAM (SAM) BatchNorm merge head, calibrated on one small frame.
        cls.cfg = dataclasses.replace(config.preset("tiny"), merge_norm="batch")
        cls.frames = synthetic.make_frames(3, 1, 600, window=0.36, shift=0.11, cell=0.32, scale=0.2)
        cls.model = random_init.random_model(cls.cfg, 11, cls.frames)

    def test_batchnorm_statistics_are_not_trivial(self):
        sd = self.model.state_dict()
        means = [k for k in sd if k.endswith("running_mean")]
        self.assertIn("merge_head.net.1.running_mean", means)
        for k in means:
            var = sd[k.replace("running_mean", "running_var")]
            self.assertGreater(float(sd[k].abs().max()), 0.0, k)
            self.assertGreater(float((var - 1).abs().max()), 1e-3, k)
            self.assertTrue(bool((var > 0).all()), k)
            self.assertGreater(int(sd[k.replace("running_mean", "num_batches_tracked")]), 0, k)

    def test_same_seed_same_bytes_and_file_round_trip(self):
        again = random_init.random_model(self.cfg, 11, self.frames)
        for k, v in self.model.state_dict().items():
            self.assertTrue(torch.equal(v, again.state_dict()[k]), k)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "w.safetensors")
            weights.save(path, self.cfg, self.model.state_dict())
            loaded = weights.load(path)
        self.assertEqual(loaded.cfg, self.cfg)
        self.model.reset()
        loaded.reset()
        a, b = self.model(*self.frames[0]), loaded(*self.frames[0])
        np.testing.assert_array_equal(a["inst_merge_feats"], b["inst_merge_feats"])
        if len(a["inst_merge_feats"]):
            np.testing.assert_allclose(np.linalg.norm(a["inst_merge_feats"], axis=1), 1.0, rtol=1e-5)
        self.assertGreater(float(np.abs(a["point_feats"]).mean()), 0.05)   # activations neither vanish ...
        self.assertLess(float(np.abs(a["point_feats"]).max()), 1e3)         # ... nor explode


if __name__ == "__main__":
    unittest.main()
