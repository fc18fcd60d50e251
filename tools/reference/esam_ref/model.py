"""The whole per-frame ESAM network (spec §2.3-§7.1) with cross-frame adapter memory; returns every stage."""
import contextlib
import time
from typing import Dict, Optional

import numpy as np
import torch
from torch import nn

from . import sparse
from .backbone import Res16UNet34C
from .config import ModelConfig
from .decoder import QueryDecoder
from .memory import MultilevelMemory
from .merge_head import MergeHead
from .pooling import GeoAwarePooling
from .postprocess import postprocess

LEVELS = ("b1p2", "b2p4", "b3p8", "b4p16")


def check_frame(points: np.ndarray, superpoints: np.ndarray, where: str = "frame"):
    """Validates one frame (N x 6 float32 xyz + normalised rgb, N contiguous superpoint ids); returns tensors."""
    points = np.asarray(points)
    superpoints = np.asarray(superpoints)
    if points.ndim != 2 or points.shape[1] != 6 or points.shape[0] == 0:
        raise ValueError(f"{where}: points must be N x 6 with N > 0, got shape {points.shape}")
    if points.dtype != np.float32:
        raise ValueError(f"{where}: points must be float32, got {points.dtype}")
    if not np.isfinite(points).all():
        raise ValueError(f"{where}: points contain NaN or infinite values")
    if superpoints.shape != (points.shape[0],) or superpoints.dtype not in (np.int32, np.int64):
        raise ValueError(f"{where}: superpoints must be int32/int64 of shape ({points.shape[0]},), got "
                         f"{superpoints.dtype} {superpoints.shape}")
    M = int(superpoints.max()) + 1
    if int(superpoints.min()) < 0 or len(np.unique(superpoints)) != M:
        raise ValueError(f"{where}: superpoint ids must be contiguous 0..M-1 with every id used")
    return torch.from_numpy(points.copy()), torch.from_numpy(superpoints.astype(np.int64)), M


class ESAM(nn.Module):
    def __init__(self, cfg: ModelConfig, reset_every_frame: bool = False):
        super().__init__()
        self.cfg = cfg
        self.backbone = Res16UNet34C(cfg)
        if cfg.memory:
            self.memory = MultilevelMemory(cfg.planes[:4], cfg.memory_scale, reset_every_frame)
        self.pool = GeoAwarePooling(cfg.point_dim, cfg.pooling)
        self.decoder = QueryDecoder(cfg)
        if cfg.merge_head:
            self.merge_head = MergeHead(cfg.d_model, cfg.merge_hidden, cfg.merge_dim, cfg.merge_norm)
        self.eval()
        self.compute_dtype = torch.float32

    def use_float64(self) -> "ESAM":
        """Every feature computation in float64 (voxel coordinates keep their float32 definition): an oracle
        whose own rounding is far below fp32's, to judge an fp32 implementation against."""
        self.double()
        self.compute_dtype = torch.float64
        return self

    # stage -> (wall seconds, process CPU seconds), accumulated while not None (benchmark)
    timings: Optional[Dict[str, tuple]] = None

    @contextlib.contextmanager
    def _stage(self, name: str):
        start, start_cpu = time.perf_counter(), time.process_time()
        yield
        if self.timings is not None:
            wall, cpu = self.timings.get(name, (0.0, 0.0))
            self.timings[name] = (wall + time.perf_counter() - start, cpu + time.process_time() - start_cpu)

    def reset(self) -> None:
        """Start of a new scene: forget the adapters' memory."""
        if self.cfg.memory:
            self.memory.reset()

    @torch.no_grad()
    def forward(self, points: np.ndarray, superpoints: np.ndarray, where: str = "frame") -> Dict[str, object]:
        """One frame. Returns every stage's output as numpy arrays (the dump set) plus 'stats'."""
        pts, sp, M = check_frame(points, superpoints, where)
        xyz, rgb = pts[:, :3].contiguous(), pts[:, 3:].contiguous()
        with self._stage("backbone"):
            coords, vfeats, p2v = sparse.voxelize(xyz, rgb, self.cfg.voxel_size)
            vfeats, xyz = vfeats.to(self.compute_dtype), xyz.to(self.compute_dtype)
            x = sparse.SparseTensor(sparse.CoordSet(coords, 1), vfeats)
            enc = self.backbone.encode(x)
        raw = [enc[k] for k in LEVELS]
        with self._stage("adapters"):
            adapted = self.memory(raw) if self.cfg.memory else raw
        with self._stage("backbone"):
            y = self.backbone.decode(enc["out_p1"], *adapted)
            point_feats = y.feats[p2v]
        with self._stage("pooling"):
            sp_feats, sp_xyz, w = self.pool(xyz, point_feats, sp, M)
        with self._stage("decoder"):
            dec = self.decoder(sp_feats, point_feats, xyz, sp, w)
        final = dec[f"mask_logits_{self.cfg.num_decoder_layers}"]
        if self.cfg.mask_pred_mode[-1] == "SP":
            # Superpoint-level last level (OneFormer3D's masks): each point takes its superpoint's logit, and
            # post-processing runs on these point-level logits as for a "P" level.
            final = final[:, sp.long()]
        with self._stage("postprocess"):
            post = postprocess(self.cfg, final, dec["cls_logits"], dec.get("boxes"), sp_xyz)

        d: Dict[str, object] = {"voxel_coords": coords.to(torch.int32), "point_feats": point_feats,
                                "sp_feats": sp_feats, "sp_xyz": sp_xyz, "gap_weights": w}
        for level in range(self.cfg.num_decoder_layers + 1):
            d[f"mask_logits_{level}"] = dec[f"mask_logits_{level}"]
        for key in ("cls_logits", "boxes", "sem_logits", "queries"):
            if key in dec:
                d[key] = dec[key]
        d["inst_masks"], d["inst_scores"] = post["inst_masks"], post["inst_scores"]
        if "inst_boxes" in post:
            d["inst_boxes"] = post["inst_boxes"]
        if self.cfg.merge_head:
            with self._stage("merge_head"):
                d["inst_merge_feats"] = self.merge_head(dec["queries"][post["query_index"]])
        d["out_p1"] = enc["out_p1"].feats
        for i in range(4):
            d[f"level{i}_coords"] = raw[i].coords.to(torch.int32)
            d[f"level{i}_raw"] = raw[i].feats
            if self.cfg.memory:
                d[f"level{i}_adapted"] = adapted[i].feats
        dumps = {k: v.numpy() for k, v in d.items()}
        dumps["stats"] = {"num_points": int(xyz.shape[0]), "num_voxels": int(coords.shape[0]), "num_superpoints": M,
                          "attention": dec["attn_stats"], "num_candidates": int(post["num_candidates"]),
                          "inst_query_index": post["query_index"].tolist(), "inst_labels": post["inst_labels"].tolist(),
                          "inst_num_points": post["inst_masks"].sum(dim=1).tolist()}
        return dumps
