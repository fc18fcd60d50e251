"""ESAM's losses (paper §3.3, eq. 4): per frame alpha * CE(cls) + BCE + Dice (masks, at every decoder level) +
beta * IoU(box) + CE(sem); between adjacent frames the contrastive loss on the merge-head features. Added to the
paper's: beta * L1 on the box centre and log size (box_l1_loss), so that boxes learn before they overlap."""
from typing import Dict, List, Optional

import torch
from torch.nn import functional as F

from .targets import FrameTargets

ALPHA, BETA = 0.5, 0.5          # paper §4.1
SEM_WEIGHT = 0.5
TAU = 0.07                      # the contrastive temperature of the official loss (spec §14)


def dice_loss(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    p = torch.sigmoid(logits)
    num = 2 * (p * target).sum(dim=1)
    den = p.sum(dim=1) + target.sum(dim=1)
    return (1 - (num + 1) / (den + 1)).mean()


def box_iou_loss(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """1 - IoU of axis-aligned corner boxes (K x 6)."""
    lo, hi = torch.maximum(pred[:, :3], target[:, :3]), torch.minimum(pred[:, 3:], target[:, 3:])
    inter = (hi - lo).clamp_min(0).prod(dim=1)
    vol = lambda b: (b[:, 3:] - b[:, :3]).clamp_min(0).prod(dim=1)
    union = vol(pred) + vol(target) - inter
    return (1 - inter / union.clamp_min(1e-6)).mean()


def box_l1_loss(centre: torch.Tensor, log_size: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """L1 on the box centre (metres) and log size against corner boxes (K x 6): a gradient also for boxes that do
    not overlap their target, where 1 - IoU has none (as DETR pairs L1 with its IoU term). Sizes below one
    voxel (2 cm; flat objects) are clamped before the log."""
    t_centre = (target[:, :3] + target[:, 3:]) / 2
    t_log = torch.log((target[:, 3:] - target[:, :3]).clamp_min(0.02))
    return (centre - t_centre).abs().mean() + (log_size - t_log).abs().mean()


def query_assignment(t: FrameTargets, query_index: torch.Tensor) -> torch.Tensor:
    """Row in t.instances of each query's instance, -1 for no-object queries."""
    lookup = {int(u): i for i, u in enumerate(t.instances)}
    return torch.tensor([lookup.get(int(t.sp_instance[j]), -1) for j in query_index.tolist()], dtype=torch.int64)


def soft_object_targets(c: torch.Tensor, num_logits: int) -> torch.Tensor:
    """Class-agnostic probability targets (Q x 2) from each query's object probability c: [c, 1 - c]
    (c = 0 for a no-object query)."""
    if num_logits != 2:
        raise ValueError(f"a soft object target needs a class-agnostic head (2 logits), not {num_logits}")
    return torch.stack([c, 1 - c], dim=1)


MASK_THRESHOLD = 0.4   # sp_score_thr: inference binarises mask probabilities here (spec §6)


@torch.no_grad()
def predicted_mask_iou(logits: torch.Tensor, t: FrameTargets, rows: torch.Tensor, mode: str) -> torch.Tensor:
    """IoU in points of each object query's last-level mask (its logits, one row per query), binarised as at
    inference, with its instance's GT mask (row `rows` of t; superpoint-level masks weigh each superpoint by
    its points). No gradient: it is a target."""
    pred = (torch.sigmoid(logits) > MASK_THRESHOLD).float()
    if mode == "SP":
        gt, w = t.sp_masks[rows], t.sp_points[None, :]
    else:
        gt, w = t.point_masks[rows], torch.ones(1, pred.shape[1])
    inter = (pred * gt * w).sum(dim=1)
    union = ((pred + gt).clamp(max=1) * w).sum(dim=1)
    return inter / union.clamp_min(1e-6)


def frame_loss(out: Dict[str, torch.Tensor], t: FrameTargets, query_index: torch.Tensor, modes: List[str],
               use_box: bool, object_target: Optional[torch.Tensor] = None,
               mask_iou_target: bool = False) -> Dict[str, torch.Tensor]:
    """object_target (U, in [0, 1], one per row of t.instances) replaces the object class's hard target 1 of
    ESAM's CE by a probability (train.py --score-target coverage); None keeps ESAM's hard targets. With
    mask_iou_target the target of each object query is also multiplied by its own mask's IoU with its instance
    (predicted_mask_iou; --score-target iou-coverage), so that wrong masks learn to score low."""
    assign = query_assignment(t, query_index)
    obj = torch.nonzero(assign >= 0).squeeze(1)
    rows = assign[obj]
    cls_logits = out["cls_logits"]
    no_object = cls_logits.shape[1] - 1
    if object_target is None and not mask_iou_target:
        cls_target = torch.where(assign >= 0, torch.zeros_like(assign), torch.full_like(assign, no_object))
    else:
        c = torch.zeros(assign.shape)
        c[obj] = 1.0 if object_target is None else object_target[rows].float()
        if mask_iou_target and obj.numel():
            c[obj] *= predicted_mask_iou(out[f"mask_logits_{len(modes) - 1}"][obj], t, rows, modes[-1])
        cls_target = soft_object_targets(c, cls_logits.shape[1])
    losses = {"cls": ALPHA * F.cross_entropy(cls_logits, cls_target)}
    zero = cls_logits.sum() * 0
    if obj.numel() == 0:
        losses.update(bce=zero, dice=zero, sem=zero)
        if use_box:
            losses["box"] = losses["box_l1"] = zero
        return losses
    bce = dice = 0
    for level, mode in enumerate(modes):
        logits = out[f"mask_logits_{level}"][obj]
        target = (t.sp_masks if mode == "SP" else t.point_masks)[rows]
        bce = bce + F.binary_cross_entropy_with_logits(logits, target)
        dice = dice + dice_loss(logits, target)
    losses["bce"], losses["dice"] = bce / len(modes), dice / len(modes)
    sem_logits = out["sem_logits"][obj]
    losses["sem"] = SEM_WEIGHT * F.cross_entropy(sem_logits, t.semantic[rows].clamp(0, sem_logits.shape[1] - 2))
    if use_box:
        r = out["boxes"][obj]
        centre = out["sp_xyz"][obj] + r[:, :3]
        size = torch.exp(r[:, 3:6].clamp(max=4.0))
        pred = torch.cat([centre - size / 2, centre + size / 2], dim=1)
        losses["box"] = BETA * box_iou_loss(pred, t.boxes[rows])
        losses["box_l1"] = BETA * box_l1_loss(centre, r[:, 3:6], t.boxes[rows])
    return losses


def instance_features(out: Dict[str, torch.Tensor], t: FrameTargets, query_index: torch.Tensor):
    """One merge feature per instance of the frame (its first query's; the queries are in random order)."""
    assign = query_assignment(t, query_index)
    feats = {}
    for qi, row in enumerate(assign.tolist()):
        if row >= 0 and int(t.instances[row]) not in feats:
            feats[int(t.instances[row])] = out["merge_feats"][qi]
    return feats


def contrastive_loss(a: Dict[int, torch.Tensor], b: Dict[int, torch.Tensor]) -> Optional[torch.Tensor]:
    """L_cont^{t->t+1} of eq. 3: instances seen in both frames are positives, the other instances of frame b
    negatives; cosine similarity (the merge features are unit length) over TAU."""
    common = sorted(set(a) & set(b))
    if not common:
        return None
    fa = torch.stack([a[i] for i in common])
    others = [i for i in sorted(b) if i not in set(common)]
    fb = torch.stack([b[i] for i in common + others])
    logits = fa @ fb.t() / TAU
    return F.cross_entropy(logits, torch.arange(len(common)))
