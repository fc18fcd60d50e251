"""The ESAM forward pass with gradients (the reference's forward is inference-only): the same modules and order
as esam_ref.model.ESAM.forward, with an optional random subset of superpoints as queries (ESAM's training-time
query sampling) and every decoder level's mask logits returned for the auxiliary losses."""
from typing import Dict, Optional

import torch

from esam_ref import sparse
from esam_ref.decoder import pool_blocked_mask, unblock_full_rows
from esam_ref.model import ESAM, LEVELS


def decoder_forward(dec, sp_feats, point_feats, xyz, sp, w, query_index: Optional[torch.Tensor]):
    M = sp_feats.shape[0]
    kv = dec.input_proj(sp_feats)
    mf_sp = dec.x_mask(sp_feats)
    mf_p = dec.x_pts_mask(torch.cat([xyz, point_feats], dim=1))
    q = dec.query_proj(sp_feats if query_index is None else sp_feats[query_index])
    modes = dec.cfg.mask_pred_mode
    out: Dict[str, torch.Tensor] = {}
    for level in range(dec.cfg.num_decoder_layers + 1):
        qn = dec.out_norm(q)
        logits = qn @ (mf_sp if modes[level] == "SP" else mf_p).t()
        out[f"mask_logits_{level}"] = logits
        if level == dec.cfg.num_decoder_layers:
            break
        with torch.no_grad():
            blocked = unblock_full_rows(torch.sigmoid(logits) < 0.5)
            if modes[level] == "P":
                blocked = pool_blocked_mask(blocked, w.detach(), sp, M)
        q = dec.cross_attn_layers[level](q, kv, blocked)
        q = dec.self_attn_layers[level](q, q)
        q = dec.ffn_layers[level](q)
    out["queries"] = qn
    out["cls_logits"] = dec.out_cls(qn)
    if dec.cfg.box_head:
        out["boxes"] = dec.out_reg(qn)
    out["sem_logits"] = dec.out_sem(qn)
    return out


def frame_forward(model: ESAM, points: torch.Tensor, sp: torch.Tensor, M: int, use_memory: bool,
                  query_index: Optional[torch.Tensor] = None) -> Dict[str, torch.Tensor]:
    """points N x 6 (xyz, normalised rgb), sp N contiguous ids. With use_memory the adapters run on (and update)
    model.memory's state, which the caller detaches between frames (truncated back-propagation)."""
    xyz, rgb = points[:, :3].contiguous(), points[:, 3:].contiguous()
    coords, vfeats, p2v = sparse.voxelize(xyz, rgb, model.cfg.voxel_size)
    enc = model.backbone.encode(sparse.SparseTensor(sparse.CoordSet(coords, 1), vfeats))
    raw = [enc[k] for k in LEVELS]
    adapted = model.memory(raw) if (use_memory and model.cfg.memory) else raw
    y = model.backbone.decode(enc["out_p1"], *adapted)
    point_feats = y.feats[p2v]
    sp_feats, sp_xyz, w = model.pool(xyz, point_feats, sp, M)
    out = decoder_forward(model.decoder, sp_feats, point_feats, xyz, sp, w, query_index)
    out["sp_xyz"] = sp_xyz if query_index is None else sp_xyz[query_index]
    if model.cfg.merge_head:
        out["merge_feats"] = model.merge_head(out["queries"])
    return out


def detach_memory(model: ESAM) -> None:
    if model.cfg.memory:
        model.memory.state = [None if s is None else (s[0], s[1].detach()) for s in model.memory.state]
