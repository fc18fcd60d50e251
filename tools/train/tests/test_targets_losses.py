"""Query supervision and the losses on hand-built frames."""
import os
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "reference"))
sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from esam_ref.pooling import GeoAwarePooling  # noqa: E402
from esam_train import losses  # noqa: E402
from esam_train.targets import frame_targets  # noqa: E402


def hand_frame():
    # 8 points, 3 superpoints: sp0 = points 0-3 (instance 5 x3, stuff x1), sp1 = 4-5 (stuff), sp2 = 6-7 (instance 9)
    xyz = np.array([[0, 0, 0], [1, 0, 0], [0, 2, 0], [0, 0, 3], [5, 5, 5], [6, 5, 5], [2, 2, 2], [3, 3, 3]], np.float32)
    sp = np.array([0, 0, 0, 0, 1, 1, 2, 2])
    inst = np.array([5, 5, 5, 0, 0, 0, 9, 9], np.int16)
    sem = np.array([7, 7, 7, 1, 2, 2, 4, 4], np.uint8)
    return xyz, sp, inst, sem


class TargetsTest(unittest.TestCase):
    def test_majority_assignment(self):
        xyz, sp, inst, sem = hand_frame()
        t = frame_targets(xyz, sp, inst, sem, 3)
        self.assertEqual(t.sp_instance.tolist(), [5, 0, 9])
        self.assertEqual(t.instances.tolist(), [5, 9])
        self.assertEqual(t.point_masks.tolist(), [[1, 1, 1, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0, 1, 1]])
        self.assertEqual(t.sp_masks.tolist(), [[1, 0, 0], [0, 0, 1]])
        self.assertEqual(t.boxes.tolist(), [[0, 0, 0, 1, 2, 0], [2, 2, 2, 3, 3, 3]])
        self.assertEqual(t.semantic.tolist(), [6, 3])  # class id - 1
        self.assertEqual(losses.query_assignment(t, torch.tensor([2, 1, 0])).tolist(), [1, -1, 0])


class LossTest(unittest.TestCase):
    def test_box_iou_loss(self):
        a = torch.tensor([[0., 0, 0, 1, 1, 1]])
        self.assertAlmostEqual(float(losses.box_iou_loss(a, a)), 0.0, places=6)
        self.assertAlmostEqual(float(losses.box_iou_loss(a, a + 5)), 1.0, places=6)
        half = torch.tensor([[0., 0, 0, 1, 1, 0.5]])
        self.assertAlmostEqual(float(losses.box_iou_loss(half, a)), 0.5, places=6)

    def test_box_l1_loss_pulls_disjoint_boxes(self):
        target = torch.tensor([[0.0, 0.0, 0.0, 1.0, 2.0, 0.005]])      # a flat box: its size clamps to 2 cm
        exact_log = torch.log(torch.tensor([[1.0, 2.0, 0.02]]))
        self.assertAlmostEqual(float(losses.box_l1_loss(torch.tensor([[0.5, 1.0, 0.0025]]), exact_log, target)), 0.0, 6)
        centre = torch.tensor([[5.0, 5.0, 5.0]], requires_grad=True)  # far away: 1 - IoU has no gradient here
        loss = losses.box_l1_loss(centre, exact_log, target)
        loss.backward()
        self.assertGreater(float(loss), 1.0)
        self.assertTrue((centre.grad > 0).all())

    def test_dice(self):
        t = torch.tensor([[1., 0, 1, 0]])
        self.assertLess(float(losses.dice_loss(torch.tensor([[20., -20, 20, -20]]), t)), 1e-6)
        self.assertGreater(float(losses.dice_loss(torch.tensor([[-20., 20, -20, 20]]), t)), 0.6)

    def test_contrastive_prefers_matching_features(self):
        e = torch.eye(4)
        good = losses.contrastive_loss({1: e[0], 2: e[1]}, {1: e[0], 2: e[1], 3: e[2]})
        bad = losses.contrastive_loss({1: e[0], 2: e[1]}, {1: e[1], 2: e[0], 3: e[2]})
        self.assertLess(float(good), 1e-5)
        self.assertGreater(float(bad), 10.0)
        self.assertIsNone(losses.contrastive_loss({1: e[0]}, {2: e[0]}))

    def test_frame_loss_lower_for_right_predictions(self):
        xyz, sp, inst, sem = hand_frame()
        t = frame_targets(xyz, sp, inst, sem, 3)
        q = torch.tensor([0, 1, 2])
        modes = ["SP", "P"]

        def outputs(right):
            s = 20.0 if right else -20.0
            return {"cls_logits": torch.tensor([[s, -s], [-s, s], [s, -s]]),
                    "mask_logits_0": s * (2 * torch.tensor([[1., 0, 0], [0, 0, 0], [0, 0, 1]]) - 1),
                    "mask_logits_1": s * (2 * torch.tensor([[1., 1, 1, 0, 0, 0, 0, 0], [0.] * 8, [0., 0, 0, 0, 0, 0, 1, 1]]) - 1),
                    "sem_logits": torch.zeros(3, 16), "boxes": torch.zeros(3, 6), "sp_xyz": torch.zeros(3, 3)}
        right = losses.frame_loss(outputs(True), t, q, modes, True)
        wrong = losses.frame_loss(outputs(False), t, q, modes, True)
        for k in ("cls", "bce", "dice"):
            self.assertLess(float(right[k]), 1e-3)
            self.assertGreater(float(wrong[k]), 0.4)


class ScoreTargetTest(unittest.TestCase):
    """--score-target: soft object targets, and the IoU of each query's own binarised mask."""

    def test_sp_points(self):
        xyz, sp, inst, sem = hand_frame()
        self.assertEqual(frame_targets(xyz, sp, inst, sem, 3).sp_points.tolist(), [4, 2, 2])

    def test_soft_targets(self):
        c = losses.soft_object_targets(torch.tensor([0.25, 0.0, 0.5]), 2)
        self.assertEqual(c.tolist(), [[0.25, 0.75], [0.0, 1.0], [0.5, 0.5]])
        with self.assertRaises(ValueError):
            losses.soft_object_targets(torch.zeros(3), 5)

    def test_mask_iou_of_superpoint_masks_weighs_points(self):
        xyz, sp, inst, sem = hand_frame()
        t = frame_targets(xyz, sp, inst, sem, 3)      # instance rows: 5 -> sp0 (4 points), 9 -> sp2 (2 points)
        # query 0 (instance 5) predicts sp0 + sp1: IoU 4 / 6; query 1 (instance 9) predicts sp2 exactly; the
        # probability 0.45 of query 1's sp1 is above the 0.4 binarisation: IoU 2 / 4.
        logit = lambda p: float(torch.logit(torch.tensor(p)))
        logits = torch.tensor([[9., 9., -9.], [-9., logit(0.45), 9.]])
        iou = losses.predicted_mask_iou(logits, t, torch.tensor([0, 1]), "SP")
        self.assertTrue(torch.allclose(iou, torch.tensor([4 / 6, 2 / 4])))

    def test_frame_loss_is_lowest_at_the_soft_target(self):
        xyz, sp, inst, sem = hand_frame()
        t = frame_targets(xyz, sp, inst, sem, 3)
        q = torch.tensor([0, 2])                        # instance 5 (row 0), instance 9 (row 1)
        cover = torch.tensor([0.8, 0.5])
        masks = 20 * (2 * torch.tensor([[1., 0, 0], [0, 0, 1]]) - 1)   # both masks exact: IoU 1

        def cls_loss(p0, p1, iou):
            lg = torch.log(torch.tensor([[p0, 1 - p0], [p1, 1 - p1]]))
            out = {"cls_logits": lg, "mask_logits_0": masks, "sem_logits": torch.zeros(2, 16)}
            return float(losses.frame_loss(out, t, q, ["SP"], False, cover, mask_iou_target=iou)["cls"])

        best = cls_loss(0.8, 0.5, True)
        for p0, p1 in ((0.99, 0.5), (0.6, 0.5), (0.8, 0.99), (0.8, 0.3)):
            self.assertGreater(cls_loss(p0, p1, True), best + 1e-4)
        self.assertAlmostEqual(cls_loss(0.8, 0.5, False), best, places=6)   # IoU 1: the same targets
        hard = losses.frame_loss({"cls_logits": torch.log(torch.tensor([[0.99, 0.01], [0.99, 0.01]])),
                                  "mask_logits_0": masks, "sem_logits": torch.zeros(2, 16)}, t, q, ["SP"], False)
        self.assertLess(float(hard["cls"]), 0.01)      # no target given: ESAM's hard object class

    def test_frame_without_instances(self):
        xyz, sp, _, sem = hand_frame()
        t = frame_targets(xyz, sp, np.zeros(8, np.int16), sem, 3)
        out = {"cls_logits": torch.tensor([[-5., 5.], [-5., 5.]]), "mask_logits_0": torch.zeros(2, 3)}
        for iou in (False, True):
            parts = losses.frame_loss(out, t, torch.tensor([0, 2]), ["SP"], False, torch.zeros(0), mask_iou_target=iou)
            self.assertLess(float(parts["cls"]), 0.01)  # both queries no-object


class AveragePoolingTest(unittest.TestCase):
    def test_average_mode_is_the_plain_mean(self):
        gen = torch.Generator().manual_seed(3)
        xyz, feats = torch.randn(10, 3, generator=gen), torch.randn(10, 4, generator=gen)
        sp = torch.tensor([0, 1, 0, 2, 2, 1, 0, 1, 2, 2])
        f, centre, w = GeoAwarePooling(4, "average")(xyz, feats, sp, 3)
        for s in range(3):
            self.assertTrue(torch.allclose(f[s], feats[sp == s].mean(0)))
            self.assertTrue(torch.allclose(centre[s], xyz[sp == s].mean(0)))
        self.assertTrue(torch.equal(w, torch.ones(10)))


if __name__ == "__main__":
    unittest.main()
