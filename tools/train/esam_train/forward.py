"""The ESAM forward pass with gradients (the reference's forward is inference-only): the same modules and order
as esam_ref.model.ESAM.forward, with an optional random subset of superpoints as queries (ESAM's training-time
query sampling); every decoder level's mask logits feed the auxiliary losses."""
from typing import Dict, Optional

import torch

from esam_ref import sparse
from esam_ref.model import ESAM, LEVELS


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
    out = model.decoder(sp_feats, point_feats, xyz, sp, w, query_index)  # the attention masks carry no gradient
    out["sp_xyz"] = sp_xyz if query_index is None else sp_xyz[query_index]
    if model.cfg.merge_head:
        out["merge_feats"] = model.merge_head(out["queries"])
    return out


def detach_memory(model: ESAM) -> None:
    if model.cfg.memory:
        model.memory.state = [None if s is None else (s[0], s[1].detach()) for s in model.memory.state]
