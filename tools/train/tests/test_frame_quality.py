"""frame_quality.py's recall breakdown: IoU-0.5 matching and the superpoint bound, on hand-made frames."""
import os
import sys
import types
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import numpy as np  # noqa: E402

import frame_quality as fq  # noqa: E402


class RecallBreakdownTest(unittest.TestCase):
    def test_recall_count_needs_iou_half(self):
        gt = np.zeros((2, 10), bool)
        gt[0, :4] = True
        gt[1, 4:10] = True
        pred = np.zeros((2, 10), bool)
        pred[0, :4] = True            # IoU 1 with GT 0
        pred[1, 4:7] = True           # IoU 3/6 = 0.5 with GT 1: counts
        self.assertEqual(fq.recall_count(pred, gt), 2)
        pred[1, 6] = False            # IoU 2/6: does not
        self.assertEqual(fq.recall_count(pred, gt), 1)
        self.assertEqual(fq.recall_count(pred[:0], gt), 0)

    def test_stages(self):
        rng = np.random.default_rng(2)
        sp = np.repeat(np.arange(4), 50)                          # 4 superpoints of 50 points
        inst = np.repeat(np.array([1, 1, 2, 0], np.int16), 50)
        inst[150:160] = 2                                          # superpoint 3 is mostly background
        cfg = types.SimpleNamespace(num_decoder_layers=1, mask_pred_mode=["SP", "SP"], sp_score_thr=0.4,
                                    num_classes=1, topk_insts=1)
        logits = np.full((4, 4), -5.0)
        logits[0, :2] = 5.0            # query 0 finds GT 1 exactly
        logits[2, 2:] = 5.0            # query 2: GT 2 plus the background superpoint, IoU 60/110 >= 0.5
        cls = np.array([[0.0, 3.0], [0.0, 3.0], [3.0, 0.0], [0.0, 3.0]]) + rng.uniform(0, 0.1, (4, 2))
        out = {"mask_logits_1": logits, "cls_logits": cls}
        model = types.SimpleNamespace(cfg=cfg)
        st = fq.stage_masks(model, out, sp, inst, [1, 2])
        gt = np.stack([inst == 1, inst == 2])
        self.assertEqual(fq.recall_count(st["superpoint bound"], gt), 2)
        self.assertTrue(np.array_equal(st["superpoint bound"][1], np.repeat([False, False, True, False], 50)))
        self.assertEqual(fq.recall_count(st["any query"], gt), 2)
        self.assertEqual(fq.recall_count(st["top-k"], gt), 1)   # top-1 by class score is query 2 only
        self.assertTrue(np.array_equal(st["top-k"][0], np.repeat([False, False, True, True], 50)))


if __name__ == "__main__":
    unittest.main()
