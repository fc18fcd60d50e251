"""Per-frame post-processing (spec §6): top-k, mask-quality rescoring, matrix NMS, thresholds, box corners.

Ties are broken deterministically: every descending sort is stable, so equal scores keep the lower index
(query index for top-k, candidate position for the NMS re-sort).
"""
from typing import Dict

import torch

from .config import ModelConfig


def sort_desc(scores: torch.Tensor) -> torch.Tensor:
    return torch.sort(scores, descending=True, stable=True).indices


def matrix_nms_linear(masks: torch.Tensor, labels: torch.Tensor, scores: torch.Tensor):
    """Matrix NMS with the linear kernel on soft masks (K x N), candidates sorted by score first.
    Returns (decayed scores, order) with `order` the candidate indices in descending decayed-score order."""
    K = scores.shape[0]
    if K == 0:
        return scores, torch.zeros(0, dtype=torch.int64)
    order = sort_desc(scores)
    masks, labels, scores = masks[order], labels[order], scores[order]
    inter = masks @ masks.t()
    area = masks.sum(dim=1)
    iou = (inter / (area[:, None] + area[None, :] - inter)).triu(diagonal=1)
    same = (labels[:, None] == labels[None, :]).triu(diagonal=1)
    decay_iou = iou * same
    comp = decay_iou.max(dim=0).values                      # comp_a = max_{h<a} IoU_ha
    decay = ((1 - decay_iou) / (1 - comp[:, None])).min(dim=0).values
    decayed = scores * decay
    resort = sort_desc(decayed)
    return decayed[resort], order[resort]


def top_candidates(cfg: ModelConfig, cls_logits: torch.Tensor):
    """Steps 1-2: the top-k (query, class) pairs by class probability. Returns (query, labels, scores)."""
    probs = torch.softmax(cls_logits, dim=1)[:, :cfg.num_classes]       # drop the no-object column
    flat = probs.reshape(-1)
    k = min(cfg.topk_insts, flat.shape[0])
    top = sort_desc(flat)[:k]
    return torch.div(top, cfg.num_classes, rounding_mode="floor"), top % cfg.num_classes, flat[top]


def postprocess(cfg: ModelConfig, mask_logits: torch.Tensor, cls_logits: torch.Tensor, boxes_raw: torch.Tensor,
                sp_xyz: torch.Tensor) -> Dict[str, torch.Tensor]:
    """mask_logits: Q x N final point-level logits. Returns the kept instances (query index, masks, scores,
    labels, corners) in descending score order."""
    query, labels, scores = top_candidates(cfg, cls_logits)
    k = query.shape[0]
    logits = mask_logits[query]
    soft = torch.sigmoid(logits)
    positive = (logits > 0).to(logits.dtype)
    mask_quality = (soft * positive).sum(dim=1) / (positive.sum(dim=1) + 1e-6)
    scores = scores * mask_quality
    scores, order = matrix_nms_linear(soft, labels, scores)
    query, labels, soft = query[order], labels[order], soft[order]
    binary = soft > cfg.sp_score_thr
    keep = (scores > cfg.inst_score_thr) & (binary.sum(dim=1) > cfg.npoint_thr)
    out = {"query_index": query[keep], "inst_masks": binary[keep].to(torch.uint8), "inst_scores": scores[keep],
           "inst_labels": labels[keep], "num_candidates": torch.tensor(k)}
    if boxes_raw is not None:
        r = boxes_raw[query[keep]]
        centre = sp_xyz[query[keep]] + r[:, :3]
        size = torch.exp(r[:, 3:6])
        out["inst_boxes"] = torch.cat([centre - size / 2, centre + size / 2], dim=1)
    return out
