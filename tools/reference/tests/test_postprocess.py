"""Matrix NMS and the rest of post-processing against naive loops written from spec §6."""
import unittest

import numpy as np
import torch

from esam_ref import config, postprocess
from esam_ref.rng import Rng


def naive_matrix_nms(masks, scores):
    """Sort by score; decay_b = min_{a<b} (1 - IoU_ab) / (1 - max_{h<a} IoU_ha); re-sort."""
    order = sorted(range(len(scores)), key=lambda i: (-scores[i], i))
    m = [masks[i].astype(np.float64) for i in order]
    s = [float(scores[i]) for i in order]
    K = len(s)
    iou = np.zeros((K, K))
    for a in range(K):
        for b in range(a + 1, K):
            inter = float(m[a] @ m[b])
            iou[a, b] = inter / (m[a].sum() + m[b].sum() - inter)
    comp = [max([iou[h, a] for h in range(a)], default=0.0) for a in range(K)]
    decayed = []
    for b in range(K):
        decay = min([(1 - iou[a, b]) / (1 - comp[a]) for a in range(b)], default=1.0)
        decayed.append(s[b] * min(decay, 1.0) if b else s[b])
    final = sorted(range(K), key=lambda i: (-decayed[i], i))
    return np.array([decayed[i] for i in final]), np.array([order[i] for i in final])


class MatrixNMSTest(unittest.TestCase):
    def test_against_naive_loop(self):
        rng = Rng(99)
        for trial in range(20):
            K, N = 1 + trial % 9, 50 + 7 * trial
            logits = rng.normal((K, N), 3.0)
            logits[K // 2] = logits[0] + rng.normal((N,), 0.3)    # a near-duplicate mask
            masks = 1 / (1 + np.exp(-logits))
            scores = rng.uniform((K,), 0.1, 1.0)
            got_s, got_o = postprocess.matrix_nms_linear(torch.tensor(masks, dtype=torch.float32),
                                                         torch.zeros(K, dtype=torch.int64),
                                                         torch.tensor(scores, dtype=torch.float32))
            want_s, want_o = naive_matrix_nms(masks.astype(np.float32), scores.astype(np.float32))
            np.testing.assert_array_equal(got_o.numpy(), want_o)
            err = np.linalg.norm(got_s.numpy() - want_s) / np.linalg.norm(want_s)
            self.assertLessEqual(err, 1e-6)
            if K > 2:
                self.assertLess(want_s.min(), scores.max())  # something actually decayed

    def test_labels_gate_decay(self):
        masks = torch.ones(2, 10) * 0.9
        s, _ = postprocess.matrix_nms_linear(masks, torch.tensor([0, 1]), torch.tensor([0.9, 0.8]))
        np.testing.assert_allclose(s.numpy(), [0.9, 0.8], rtol=1e-7)

    def test_postprocess_naive(self):
        cfg = config.ModelConfig(topk_insts=5, inst_score_thr=0.2, npoint_thr=8)
        rng = Rng(5)
        Q, N = 9, 40
        L = torch.tensor(rng.normal((Q, N), 4.0), dtype=torch.float32)
        cls = torch.tensor(rng.normal((Q, 2), 1.0), dtype=torch.float32)
        boxes = torch.tensor(rng.normal((Q, 6), 0.3), dtype=torch.float32)
        xyz = torch.tensor(rng.normal((Q, 3)), dtype=torch.float32)
        out = postprocess.postprocess(cfg, L, cls, boxes, xyz)
        # naive
        p = np.exp(cls.numpy().astype(np.float64))
        prob = p[:, 0] / p.sum(1)
        top = sorted(range(Q), key=lambda i: (-prob[i], i))[:5]
        P = 1 / (1 + np.exp(-L.numpy()[top].astype(np.float64)))
        pos = (L.numpy()[top] > 0)
        sc = prob[top] * (P * pos).sum(1) / (pos.sum(1) + 1e-6)
        ds, do = naive_matrix_nms(P, sc)
        keep = [i for i in range(len(ds)) if ds[i] > 0.2 and (P[do[i]] > 0.4).sum() > 8]
        want_q = [top[do[i]] for i in keep]
        self.assertEqual(out["query_index"].tolist(), want_q)
        self.assertGreater(len(want_q), 0)
        np.testing.assert_allclose(out["inst_scores"].numpy(), ds[keep], rtol=1e-5)
        np.testing.assert_array_equal(out["inst_masks"].numpy(), (P[[do[i] for i in keep]] > 0.4).astype(np.uint8))
        r = boxes.numpy()[want_q].astype(np.float64)
        c = xyz.numpy()[want_q] + r[:, :3]
        size = np.exp(r[:, 3:])
        np.testing.assert_allclose(out["inst_boxes"].numpy(), np.concatenate([c - size / 2, c + size / 2], 1),
                                   rtol=1e-5, atol=1e-6)


if __name__ == "__main__":
    unittest.main()
