"""Dual-level query decoder and heads (spec §5)."""
import math
from typing import Dict, List

import torch
from torch import nn
from torch.nn import functional as F

from .config import ModelConfig
from .pooling import segment_mean


class MultiheadAttention(nn.Module):
    """PyTorch-layout MHA (packed in_proj q|k|v, out_proj) written out: blocked entries get -inf."""

    def __init__(self, d: int, heads: int):
        super().__init__()
        self.heads = heads
        self.in_proj_weight = nn.Parameter(torch.zeros(3 * d, d))
        self.in_proj_bias = nn.Parameter(torch.zeros(3 * d))
        self.out_proj = nn.Linear(d, d)

    def forward(self, q: torch.Tensor, kv: torch.Tensor, blocked: torch.Tensor = None) -> torch.Tensor:
        d = q.shape[1]
        W, b = self.in_proj_weight, self.in_proj_bias
        Q = F.linear(q, W[:d], b[:d])
        K = F.linear(kv, W[d:2 * d], b[d:2 * d])
        V = F.linear(kv, W[2 * d:], b[2 * d:])
        h, hd = self.heads, d // self.heads
        Q = Q.reshape(-1, h, hd).transpose(0, 1)
        K = K.reshape(-1, h, hd).transpose(0, 1)
        V = V.reshape(-1, h, hd).transpose(0, 1)
        scores = Q @ K.transpose(1, 2) / math.sqrt(hd)
        if blocked is not None:
            scores = scores.masked_fill(blocked[None], -torch.inf)
        out = (torch.softmax(scores, dim=-1) @ V).transpose(0, 1).reshape(-1, d)
        return self.out_proj(out)


class AttentionLayer(nn.Module):
    """Post-norm residual attention: x <- LN(x + MHA(x, kv, kv, mask))."""

    def __init__(self, d: int, heads: int):
        super().__init__()
        self.attn = MultiheadAttention(d, heads)
        self.norm = nn.LayerNorm(d)

    def forward(self, x, kv, blocked=None):
        return self.norm(x + self.attn(x, kv, blocked))


class FFNLayer(nn.Module):
    def __init__(self, d: int, hidden: int):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(d, hidden), nn.GELU(), nn.Dropout(0.0), nn.Linear(hidden, d))
        self.norm = nn.LayerNorm(d)

    def forward(self, x):
        return self.norm(x + self.net(x))


def unblock_full_rows(blocked: torch.Tensor) -> torch.Tensor:
    """A row that blocks every key is set entirely unblocked."""
    return blocked & ~blocked.all(dim=1, keepdim=True)


def pool_blocked_mask(blocked_p: torch.Tensor, w: torch.Tensor, sp: torch.Tensor, M: int) -> torch.Tensor:
    """Point-level blocked mask (Q x N) -> superpoint level (spec §5.4): mean over P_s of B * w > 0.5, with every
    entry equal to its row minimum forced unblocked."""
    score = segment_mean((blocked_p.to(w.dtype) * w[None]).t(), sp, M).t()
    return (score > 0.5) & ~(score == score.min(dim=1, keepdim=True).values)


class QueryDecoder(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        C, d = cfg.point_dim, cfg.d_model
        self.cfg = cfg
        self.input_proj = nn.Sequential(nn.Linear(C, d), nn.LayerNorm(d), nn.ReLU())
        self.query_proj = nn.Sequential(nn.Linear(C, d), nn.ReLU(), nn.Linear(d, d))
        L = cfg.num_decoder_layers
        self.cross_attn_layers = nn.ModuleList([AttentionLayer(d, cfg.num_heads) for _ in range(L)])
        self.self_attn_layers = nn.ModuleList([AttentionLayer(d, cfg.num_heads) for _ in range(L)])
        self.ffn_layers = nn.ModuleList([FFNLayer(d, cfg.ffn_dim) for _ in range(L)])
        self.out_norm = nn.LayerNorm(d)
        self.out_cls = nn.Sequential(nn.Linear(d, d), nn.ReLU(), nn.Linear(d, cfg.num_classes + 1))
        self.x_mask = nn.Sequential(nn.Linear(C, d), nn.ReLU(), nn.Linear(d, d))
        self.x_pts_mask = nn.Sequential(nn.Linear(C + 3, d), nn.ReLU(), nn.Linear(d, d))
        if cfg.box_head:
            self.out_reg = nn.Sequential(nn.Linear(d, d), nn.ReLU(), nn.Linear(d, 6))
        self.out_sem = nn.Linear(d, cfg.num_sem_classes + 1)

    def forward(self, sp_feats, point_feats, xyz, sp, w, query_index=None) -> Dict[str, torch.Tensor]:
        """Returns mask logits per level, blocked masks and statistics, and the final-level head outputs.
        query_index: the superpoints that become queries (training samples a subset); default all of them."""
        M = sp_feats.shape[0]
        kv = self.input_proj(sp_feats)
        mf_sp = self.x_mask(sp_feats)
        modes = self.cfg.mask_pred_mode
        mf_p = self.x_pts_mask(torch.cat([xyz, point_feats], dim=1)) if "P" in modes else None
        q = self.query_proj(sp_feats if query_index is None else sp_feats[query_index])
        out: Dict[str, torch.Tensor] = {}
        stats: List[Dict[str, int]] = []
        for level in range(self.cfg.num_decoder_layers + 1):
            qn = self.out_norm(q)
            logits = qn @ (mf_sp if modes[level] == "SP" else mf_p).t()
            out[f"mask_logits_{level}"] = logits
            if level == self.cfg.num_decoder_layers:
                break
            raw_blocked = torch.sigmoid(logits) < 0.5
            blocked = unblock_full_rows(raw_blocked)
            if modes[level] == "P":
                blocked = pool_blocked_mask(blocked, w, sp, M)
            stats.append({"level": level, "entries": int(blocked.numel()), "blocked": int(blocked.sum()),
                          "rows_fully_blocked_before_unblock": int(raw_blocked.all(dim=1).sum())})
            q = self.cross_attn_layers[level](q, kv, blocked)
            q = self.self_attn_layers[level](q, q)
            q = self.ffn_layers[level](q)
        out["queries"] = qn
        out["cls_logits"] = self.out_cls(qn)
        if self.cfg.box_head:
            out["boxes"] = self.out_reg(qn)
        out["sem_logits"] = self.out_sem(qn)
        out["attn_stats"] = stats
        return out
