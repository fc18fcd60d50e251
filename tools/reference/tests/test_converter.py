"""tools/convert_checkpoint.py on a synthetic mmengine-like checkpoint and on broken ones."""
import os
import sys
import tempfile
import unittest

import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
import convert_checkpoint  # noqa: E402

from esam_ref import config, safetensors_io  # noqa: E402
from esam_ref.model import ESAM  # noqa: E402


def fake_state_dict(variant: str):
    """Full-size official layout with seeded random values (not calibrated: only the layout matters)."""
    torch.manual_seed(0)
    sd = ESAM(config.preset(variant)).state_dict()
    return {k: (torch.tensor(7, dtype=torch.int64) if k.endswith("num_batches_tracked")
                else torch.randn(v.shape) * 0.1) for k, v in sd.items()}


class ConverterTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory()
        cls.sd = fake_state_dict("esam")
        cls.pth = os.path.join(cls.dir.name, "esam.pth")
        torch.save({"meta": {"epoch": 12}, "state_dict": cls.sd, "optimizer": {"state": {}}}, cls.pth)

    @classmethod
    def tearDownClass(cls):
        cls.dir.cleanup()

    def test_converts_and_checks(self):
        out = os.path.join(self.dir.name, "esam.safetensors")
        self.assertEqual(convert_checkpoint.main([self.pth, out, "--check"]), 0)
        tensors, meta = safetensors_io.read(out)
        self.assertEqual(meta["variant"], "esam")   # derived from the merge head's BatchNorm keys
        self.assertEqual(meta["format"], "esam-vk-weights")
        self.assertEqual(config.ModelConfig.from_json(meta["config"]).merge_norm, "batch")
        self.assertEqual(len(tensors), 553)          # 547 + the merge head's BatchNorm statistics
        self.assertEqual(tensors["merge_head.net.1.num_batches_tracked"].dtype.name, "int64")
        self.assertTrue(torch.equal(torch.from_numpy(tensors["backbone.conv0p1s1.kernel"]),
                                    self.sd["backbone.conv0p1s1.kernel"]))

    def test_esam_e_layout_has_547_tensors(self):
        cfg = convert_checkpoint.derive_config({k: v for k, v in self.sd.items() if "running" not in k or
                                                not k.startswith("merge_head")})
        self.assertEqual(cfg.variant, "esam-e")
        sd = ESAM(cfg).state_dict()
        self.assertEqual(len(sd), 547)
        self.assertAlmostEqual(sum(p.numel() for p in ESAM(cfg).parameters()) / 1e6, 46.76, places=2)

    def test_reports_every_bad_key(self):
        sd = dict(self.sd)
        del sd["decoder.out_norm.weight"]
        del sd["backbone.block3.1.conv2.kernel"]
        sd["backbone.bn0.bn.bias"] = torch.zeros(31)
        sd["decoder.query.weight"] = torch.zeros(4, 256)
        out = os.path.join(self.dir.name, "bad.safetensors")
        with self.assertRaises(convert_checkpoint.ConversionError) as ctx:
            convert_checkpoint.convert_state_dict(sd, out, "<memory>", "esam")
        text = str(ctx.exception)
        for key in ("missing key decoder.out_norm.weight", "missing key backbone.block3.1.conv2.kernel",
                    "key backbone.bn0.bn.bias has shape [31], expected [32]", "unexpected key decoder.query.weight"):
            self.assertIn(key, text)
        self.assertIn("4 problems", text)
        self.assertFalse(os.path.exists(out))

    def test_wrong_variant_and_bad_files(self):
        out = os.path.join(self.dir.name, "x.safetensors")
        with self.assertRaises(convert_checkpoint.ConversionError) as ctx:   # BN keys given as esam-e
            convert_checkpoint.convert_state_dict(self.sd, out, "<memory>", "esam-e")
        self.assertIn("unexpected key merge_head.net.1.running_mean", str(ctx.exception))
        junk = os.path.join(self.dir.name, "junk.pth")
        with open(junk, "wb") as f:
            f.write(b"not a checkpoint")
        self.assertEqual(convert_checkpoint.main([junk, out]), 1)
        plain = os.path.join(self.dir.name, "plain.pth")
        torch.save({"model": {}}, plain)
        with self.assertRaises(convert_checkpoint.ConversionError) as ctx:
            convert_checkpoint.convert(plain, out)
        self.assertIn("no 'state_dict'", str(ctx.exception))


if __name__ == "__main__":
    unittest.main()
