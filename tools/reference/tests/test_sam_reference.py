"""The SAM reference on the committed fixture tests/fixtures/sam_tiny/ reproduces every stored dump, and
checks of the parts the C++ side must get exactly right (window padding, label embeddings, dense PE)."""
import json
import os
import tempfile
import unittest

import numpy as np
import torch

from sam_ref import config, random_init, weights
from sam_ref.model import Sam, best_of_multimask, single_clicks

FIXTURE = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "..", "tests", "fixtures", "sam_tiny"))
TOL = 2e-5  # normalised max error: the fixture is fp32 and BLAS libraries round differently


def norm_err(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-30))


class FixtureTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        torch.set_num_threads(1)
        cls.model = Sam.from_file(os.path.join(FIXTURE, "weights.safetensors"))
        cls.stored = {n[:-4]: np.load(os.path.join(FIXTURE, n)) for n in os.listdir(FIXTURE) if n.endswith(".npy")}
        with open(os.path.join(FIXTURE, "meta.json")) as f:
            cls.meta = json.load(f)

    def test_architecture(self):
        self.assertEqual(self.model.cfg, config.TINY)

    def test_reproduces_every_dump(self):
        # The fixture was computed in float64 (make_sam_fixture.py); so is its reproduction.
        s = self.stored
        model = Sam.from_file(os.path.join(FIXTURE, "weights.safetensors"), torch.float64)
        got = model.encode(s["input"])
        coords, labels = single_clicks(s["prompts"])
        np.testing.assert_array_equal(labels, s["point_labels"])
        got.update(model.decode(s["image_embedding"], coords, labels))
        got.update(prompts=s["prompts"], point_labels=labels)
        self.assertEqual(set(got), set(s))
        for k, v in s.items():
            self.assertEqual(got[k].shape, v.shape, k)
            self.assertLess(norm_err(got[k], v), TOL, k)
        np.testing.assert_array_equal(s["neck"].transpose(2, 0, 1), s["image_embedding"])
        np.testing.assert_array_equal(s["low_res_logits"], s["low_res_logits_all"][:, 1:])
        _, _, idx = best_of_multimask(s["low_res_logits"], s["iou_predictions"])
        self.assertEqual((idx + 1).tolist(), self.meta["best_multimask_index"])

    def test_weights_regenerate_bit_identically(self):
        t = random_init.random_weights(config.TINY, self.meta["weight_seed"])
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "w.safetensors")
            weights.save(path, config.TINY, t, {"random_seed": self.meta["weight_seed"]})
            with open(path, "rb") as a, open(os.path.join(FIXTURE, "weights.safetensors"), "rb") as b:
                self.assertEqual(a.read(), b.read())

    def test_fixture_exercises_padding(self):
        cfg = self.model.cfg
        sides = [cfg.img_size // 8, cfg.img_size // 16, cfg.img_size // 16]
        for L, side in zip((1, 2, 3), sides):
            self.assertNotEqual(side % cfg.window_sizes[L], 0, f"stage {L} would not pad")
        self.assertTrue(np.all(self.stored["input"][:, self.meta["content_rows"]:] == 0))
        self.assertGreater(np.abs(self.stored["input"]).min(axis=0)[: self.meta["content_rows"]].max(), 0)

    def test_padding_tokens_take_part(self):
        # Zero-padded tokens join the softmax (no mask): the result differs from attending within the image only.
        blk = self.model.image_encoder.layers[1].blocks[0]
        x = torch.from_numpy(self.stored["layers.0"])[None]
        full = blk(x)
        crop = x[:, :14, :14]  # 14 = 2 windows of 7: no padding, so windows see only real tokens
        self.assertGreater(float((blk(crop) - full[:, :14, :14]).abs().max()), 1e-3)

    def test_label_embeddings(self):
        pe = self.model.prompt_encoder
        c = torch.tensor([[[3.0, 4.0], [0.0, 0.0], [9.0, 1.0]]])
        out = pe.embed_points(c, torch.tensor([[1, -1, 0]]))
        enc = pe.pe_layer.encode((c + 0.5) / self.model.cfg.img_size)
        torch.testing.assert_close(out[0, 0], enc[0, 0] + pe.point_embeddings[1].weight[0])
        torch.testing.assert_close(out[0, 1], pe.not_a_point_embed.weight[0])
        torch.testing.assert_close(out[0, 2], enc[0, 2] + pe.point_embeddings[0].weight[0])

    def test_dense_pe_is_cell_centres_x_first(self):
        pe = self.model.prompt_encoder.pe_layer
        g = self.model.cfg.grid
        dense = pe.dense(g)
        i, j = 2, 5  # row 2, column 5
        xy = torch.tensor([(j + 0.5) / g, (i + 0.5) / g])
        torch.testing.assert_close(dense[:, i, j], pe.encode(xy))


if __name__ == "__main__":
    unittest.main()
