"""Model pieces against independent implementations, and the committed golden fixture against a re-run."""
import os
import unittest

import numpy as np
import torch

from esam_ref import blas, config, decoder, dumps, pooling, sparse, weights
from esam_ref.memory import MultilevelMemory
from esam_ref.model import ESAM, check_frame
from esam_ref.rng import Rng

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
FIXTURE = os.path.join(ROOT, "tests", "fixtures", "model_tiny")


def t(a):
    return torch.tensor(np.asarray(a), dtype=torch.float32)


def rel_err(a, b):
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-30))


class PiecesTest(unittest.TestCase):
    def setUp(self):
        self.rng = Rng(21)

    def test_attention_matches_torch_multihead(self):
        d, h, Q, M = 32, 4, 7, 11
        ours = decoder.MultiheadAttention(d, h)
        ref = torch.nn.MultiheadAttention(d, h)
        with torch.no_grad():
            for p in list(ours.parameters()):
                p.copy_(t(self.rng.normal(tuple(p.shape), 0.3)))
        ref.load_state_dict(ours.state_dict())      # same key names and layout
        q, kv = t(self.rng.normal((Q, d))), t(self.rng.normal((M, d)))
        blocked = torch.from_numpy(self.rng.uniform((Q, M)) < 0.4)
        blocked[2] = True
        blocked = decoder.unblock_full_rows(blocked)
        self.assertFalse(bool(blocked[2].any()))
        with torch.no_grad():
            got = ours(q, kv, blocked)
            want, _ = ref(q[:, None], kv[:, None], kv[:, None], attn_mask=blocked, need_weights=False)
        self.assertLessEqual(rel_err(got, want[:, 0]), 1e-6)

    def test_geo_aware_pooling_naive(self):
        C, N, M = 6, 90, 7
        pool = pooling.GeoAwarePooling(C)
        with torch.no_grad():
            for p in pool.parameters():
                p.copy_(t(self.rng.normal(tuple(p.shape), 0.5)))
        xyz = t(self.rng.normal((N, 3)))
        feats = t(np.abs(self.rng.normal((N, C))))
        sp = torch.from_numpy(np.concatenate([np.arange(M), self.rng.integers(N - M, M - 1)]))
        sp[5] = M - 1                                 # superpoint M-1 ...
        sp[sp == M - 1] = 0
        sp[5] = M - 1                                 # ... now has exactly one point
        with torch.no_grad():
            sf, centre, w = pool(xyz, feats, sp, M)
            want_f = np.zeros((M, C))
            for s in range(M):
                idx = (sp == s).nonzero().squeeze(1)
                p = xyz[idx].double()
                c = p.mean(0)
                diam = float((p.max(0).values - p.min(0).values).max())
                z = pool.pts_proj1((xyz[idx] - c.float()) / (diam + 0.01))
                g = z.max(0).values
                ww = 2 * torch.sigmoid(pool.pts_proj2(torch.cat([z, g.expand_as(z)], 1))).squeeze(1)
                want_f[s] = ((ww[:, None] * feats[idx]).mean(0) + g).numpy()
                self.assertLessEqual(rel_err(centre[s], c), 1e-6)
                self.assertLessEqual(rel_err(w[idx], ww), 1e-6)
        self.assertLessEqual(rel_err(sf, want_f), 1e-6)

    def test_pooled_blocked_mask_naive(self):
        Q, N, M = 5, 60, 6
        sp = torch.from_numpy(np.concatenate([np.arange(M), self.rng.integers(N - M, M)]))
        blocked = torch.from_numpy(self.rng.uniform((Q, N)) < 0.6)
        w = t(self.rng.uniform((N,), 0.0, 2.0))
        got = decoder.pool_blocked_mask(blocked, w, sp, M)
        for q in range(Q):
            score = [float(sum(blocked[q, j] * w[j] for j in range(N) if sp[j] == s)) / int((sp == s).sum())
                     for s in range(M)]
            low = min(score)
            want = [sc > 0.5 and sc != low for sc in score]
            self.assertEqual(got[q].tolist(), want)
            self.assertFalse(all(got[q].tolist()))

    def test_memory_aliasing_and_union_max(self):
        mem = MultilevelMemory([3], scale=2.5)
        with torch.no_grad():
            for p in mem.parameters():
                p.copy_(t(self.rng.normal(tuple(p.shape), 0.4)))
            for m in mem.modules():
                if isinstance(m, torch.nn.BatchNorm1d):
                    m.running_var.fill_(1.7)
                    m.running_mean.fill_(0.2)
        c0 = torch.tensor([[0, 0, 0], [2, 0, 0], [2, 2, 0], [-2, 0, 2]])
        x0 = sparse.SparseTensor(sparse.CoordSet(c0, 2), t(self.rng.normal((4, 3))))
        with torch.no_grad():
            out0 = mem([x0])[0]
        self.assertTrue(torch.equal(mem.state[0][1], out0.feats))    # frame 0 stores the adapted features
        c1 = torch.tensor([[2, 0, 0], [4, 0, 0], [40, 40, 40]])       # one voxel far outside the next box
        x1 = sparse.SparseTensor(sparse.CoordSet(c1, 2), t(self.rng.normal((3, 3))))
        with torch.no_grad():
            mem([x1])
        coords, feats = mem.state[0]
        self.assertEqual(len(coords), 6)
        np.testing.assert_array_equal(feats[1].numpy(), torch.maximum(out0.feats[1], x1.feats[0]).numpy())
        np.testing.assert_array_equal(feats[4].numpy(), x1.feats[1].numpy())   # raw, not adapted
        # box: the current frame spans [2, 40] per axis -> margin 0.75 * 38 = 28.5 -> [-26.5, 68.5]: all in
        sel = mem.select_context(coords, c1)
        self.assertTrue(bool(sel.all()))
        sel = mem.select_context(torch.cat([coords, torch.tensor([[-28, 0, 0]])]), c1)
        self.assertFalse(bool(sel[-1]))

    def test_bad_frames_are_errors(self):
        pts = self.rng.normal((10, 6)).astype(np.float32)
        sp = np.arange(10, dtype=np.int32) % 3
        check_frame(pts, sp)
        for bad_pts, bad_sp, what in [(pts[:, :5], sp, "N x 6"), (pts.astype(np.float64), sp, "float32"),
                                      (np.where(np.arange(60).reshape(10, 6) == 7, np.nan, pts).astype(np.float32),
                                       sp, "NaN"), (pts, sp * 2, "contiguous"), (pts, sp[:9], "shape"),
                                      (pts[:0], sp[:0], "N > 0")]:
            with self.assertRaises(ValueError) as ctx:
                check_frame(bad_pts, bad_sp, "f.npy")
            self.assertIn(what, str(ctx.exception))
            self.assertIn("f.npy", str(ctx.exception))


@unittest.skipUnless(os.path.isdir(FIXTURE), "golden fixture not present")
class FixtureTest(unittest.TestCase):
    def test_fixture_reproduces(self):
        """Bit-identical under the netlib BLAS the fixture was made with; within the parity bar (1e-5, integer
        outputs exact) under another BLAS, whose summation order differs."""
        torch.set_num_threads(1)
        tol = 0.0 if "/blas/libblas" in blas.in_use() else 1e-5
        model = weights.load(os.path.join(FIXTURE, "weights.safetensors"))
        model.reset()
        frames = sorted(f for f in os.listdir(FIXTURE) if f.startswith("frame_"))
        self.assertEqual(len(frames), 3)
        for f in frames:
            want = dumps.read_frame(os.path.join(FIXTURE, f))
            got = model(want["input_points"], want["input_superpoints"])
            names = set(want) - {"input_points", "input_superpoints"}
            self.assertEqual(names, set(got) - {"stats"})
            for name in sorted(names):
                if np.issubdtype(want[name].dtype, np.floating):
                    self.assertLessEqual(rel_err(got[name], want[name]), tol, f"{f}/{name}")
                else:
                    np.testing.assert_array_equal(got[name], want[name], f"{f}/{name}")
            self.assertGreaterEqual(len(want["inst_scores"]), 2)

    def test_float64_oracle_agrees_with_the_fixture(self):
        """--float64: the same voxels and instances as the fp32 fixture, features within the fp32 parity bar,
        and float64 dumps."""
        model = weights.load(os.path.join(FIXTURE, "weights.safetensors")).use_float64()
        model.reset()
        for f in sorted(x for x in os.listdir(FIXTURE) if x.startswith("frame_")):
            want = dumps.read_frame(os.path.join(FIXTURE, f))
            got = model(want["input_points"], want["input_superpoints"])
            self.assertEqual(got["point_feats"].dtype, np.float64)
            np.testing.assert_array_equal(got["voxel_coords"], want["voxel_coords"])
            np.testing.assert_array_equal(got["inst_masks"], want["inst_masks"])
            for name in ("point_feats", "sp_feats", "mask_logits_3", "inst_scores"):
                self.assertLessEqual(rel_err(got[name], want[name]), 1e-5, f"{f}/{name}")


if __name__ == "__main__":
    unittest.main()


@unittest.skipUnless(os.path.isdir(FIXTURE), "golden fixture not present")
class EdgeCaseTest(unittest.TestCase):
    """Small and odd frames give a defined result: one superpoint, fewer points than npoint_thr."""

    def test_one_superpoint_and_few_points(self):
        model = weights.load(os.path.join(FIXTURE, "weights.safetensors"))
        pts = dumps.read_frame(os.path.join(FIXTURE, "frame_0000"))["input_points"]
        for n, m in [(300, 1), (15, 3), (1, 1)]:
            model.reset()
            sp = (np.arange(n) % m).astype(np.int32)
            out = model(pts[:n], sp)
            self.assertEqual(out["sp_feats"].shape, (m, model.cfg.point_dim))
            self.assertEqual(out["mask_logits_3"].shape, (m, n))
            self.assertTrue(np.isfinite(out["mask_logits_3"]).all())
            k = len(out["inst_scores"])
            self.assertEqual(out["inst_masks"].shape, (k, n))
            self.assertTrue((out["inst_masks"].sum(1) > model.cfg.npoint_thr).all())
            if n <= model.cfg.npoint_thr:
                self.assertEqual(k, 0)

    def test_superpoint_level_last_masks_are_unions_of_superpoints(self):
        """mask_pred_mode ending in "SP" (the small-sp preset): the last logits are M x M, and every kept mask
        takes whole superpoints (each point gets its superpoint's logit before post-processing)."""
        import dataclasses
        base = weights.load(os.path.join(FIXTURE, "weights.safetensors"))
        cfg = dataclasses.replace(base.cfg, mask_pred_mode=["SP"] * (base.cfg.num_decoder_layers + 1),
                                  inst_score_thr=0.0, npoint_thr=0).validate()
        model = ESAM(cfg)
        model.load_state_dict(base.state_dict())
        model.eval()
        frame = dumps.read_frame(os.path.join(FIXTURE, "frame_0000"))
        sp = frame["input_superpoints"]
        out = model(frame["input_points"], sp)
        M = int(sp.max()) + 1
        self.assertEqual(out["mask_logits_3"].shape, (M, M))
        masks = out["inst_masks"]
        self.assertGreater(len(masks), 0)
        for s in range(M):
            cols = masks[:, sp == s]
            self.assertTrue((cols == cols[:, :1]).all(), f"superpoint {s} is split by a mask")

