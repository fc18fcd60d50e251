"""SAM weights files: the safetensors round trip, the byte layout (8-byte header length, space-padded JSON
header, __metadata__), the atomic write, and clear errors."""
import json
import os
import struct
import tempfile
import unittest

import numpy as np

from sam_ref import config, random_init, weights


class SamWeightsTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.path = os.path.join(self.dir.name, "w.safetensors")
        self.t = random_init.random_weights(config.TINY, 9)

    def tearDown(self):
        self.dir.cleanup()

    def test_round_trip_and_layout(self):
        weights.save(self.path, config.TINY, self.t, {"random_seed": 9})
        self.assertEqual(os.listdir(self.dir.name), ["w.safetensors"])  # no temporary file left
        cfg, got, source = weights.load(self.path)
        self.assertEqual(cfg, config.TINY)
        self.assertEqual(source, {"random_seed": 9})
        self.assertEqual(set(got), set(self.t))
        for k, v in self.t.items():
            self.assertEqual(got[k].dtype, np.float32)
            np.testing.assert_array_equal(got[k], v, err_msg=k)
        with open(self.path, "rb") as f:
            raw = f.read()
        (n,) = struct.unpack("<Q", raw[:8])
        self.assertEqual(n % 8, 0)
        header = json.loads(raw[8:8 + n])
        meta = header.pop("__metadata__")
        self.assertEqual(meta["format"], "esam-vk-sam")
        self.assertEqual(meta["format_version"], "1")
        self.assertEqual(json.loads(meta["architecture"])["window_sizes"], [7, 7, 14, 7])
        end = 0
        for k, info in header.items():
            self.assertEqual(info["dtype"], "F32")
            self.assertEqual(tuple(info["shape"]), self.t[k].shape)
            end = max(end, info["data_offsets"][1])
        self.assertEqual(end, len(raw) - 8 - n)

    def test_contract_key_names(self):
        lay = weights.layout(config.MINISAM)
        self.assertEqual(len(lay), 317)
        self.assertEqual(lay["image_encoder.layers.1.blocks.0.attn.qkv.weight"], (384, 128))
        self.assertEqual(lay["image_encoder.layers.3.blocks.1.attn.attention_bias_table"], (10, 49, 49))
        self.assertEqual(lay["mask_decoder.transformer.layers.0.cross_attn_token_to_image.q_proj.weight"], (128, 256))
        self.assertEqual(lay["mask_decoder.output_upscaling.3.weight"], (64, 32, 2, 2))
        self.assertEqual(lay["mask_decoder.iou_prediction_head.layers.2.weight"], (4, 256))
        self.assertEqual(lay["prompt_encoder.no_mask_embed.weight"], (1, 256))

    def test_bad_files_are_clear_errors(self):
        bad = dict(self.t)
        del bad["mask_decoder.iou_token.weight"]
        bad["extra"] = np.zeros(3, np.float32)
        with self.assertRaises(ValueError) as ctx:
            weights.save(self.path, config.TINY, bad, {})
        self.assertIn("missing mask_decoder.iou_token.weight", str(ctx.exception))
        self.assertIn("unexpected extra", str(ctx.exception))
        self.assertFalse(os.path.exists(self.path))
        from esam_ref import safetensors_io
        safetensors_io.write(self.path, {"x": np.zeros(2, np.float32)}, {"format": "other"})
        with self.assertRaisesRegex(ValueError, "not an esam-vk-sam v1 file"):
            weights.load(self.path)


if __name__ == "__main__":
    unittest.main()
