"""The model configuration stored in a weights file's "config" metadata (mirrors include/esam/model/config.h)."""
import dataclasses
import json
from typing import List


@dataclasses.dataclass
class ModelConfig:
    variant: str = "esam-e"
    in_channels: int = 3
    conv0_kernel: int = 5
    init_dim: int = 32
    planes: List[int] = dataclasses.field(default_factory=lambda: [32, 64, 128, 256, 256, 128, 96, 96])
    layers: List[int] = dataclasses.field(default_factory=lambda: [2, 3, 4, 6, 2, 2, 2, 2])
    memory: bool = True
    d_model: int = 256
    num_heads: int = 8
    ffn_dim: int = 1024
    num_decoder_layers: int = 3
    num_classes: int = 1
    num_sem_classes: int = 200
    box_head: bool = True
    merge_head: bool = True
    merge_hidden: int = 512
    merge_dim: int = 256
    merge_norm: str = "layer"
    mask_pred_mode: List[str] = dataclasses.field(default_factory=lambda: ["SP", "SP", "P", "P"])
    voxel_size: float = 0.02
    topk_insts: int = 20
    inst_score_thr: float = 0.3
    sp_score_thr: float = 0.4
    npoint_thr: int = 100
    kmeans_clusters: int = 20
    memory_scale: float = 2.5
    pooling: str = "geometric"  # "average": the ablation of the paper's Table 5 (plain mean of point features)

    @property
    def point_dim(self) -> int:
        """Backbone output channels = pooling channels (96 in ESAM)."""
        return self.planes[7]

    def validate(self) -> "ModelConfig":
        def need(cond, what):
            if not cond:
                raise ValueError(f"model config: {what}")
        need(self.pooling in ("geometric", "average"), f"pooling must be 'geometric' or 'average', got {self.pooling!r}")
        need(self.merge_norm in ("layer", "batch"), f"merge_norm must be 'layer' or 'batch', got {self.merge_norm!r}")
        need(len(self.planes) == 8 and len(self.layers) == 8, "planes and layers need 8 entries")
        need(all(p > 0 for p in self.planes) and all(n >= 1 for n in self.layers), "planes/layers must be positive")
        need(len(self.mask_pred_mode) == self.num_decoder_layers + 1, "mask_pred_mode needs num_decoder_layers + 1 entries")
        need(all(m in ("SP", "P") for m in self.mask_pred_mode), "mask_pred_mode entries must be 'SP' or 'P'")
        need(self.d_model % self.num_heads == 0, "d_model must be a multiple of num_heads")
        need(self.conv0_kernel % 2 == 1, "conv0_kernel must be odd")
        need(self.voxel_size > 0 and self.memory_scale >= 1.0, "voxel_size > 0 and memory_scale >= 1 required")
        return self

    def to_json(self) -> str:
        return json.dumps(dataclasses.asdict(self), sort_keys=False)

    @staticmethod
    def from_json(text: str) -> "ModelConfig":
        raw = json.loads(text)
        if not isinstance(raw, dict):
            raise ValueError("model config: the config metadata must be a JSON object")
        known = {f.name for f in dataclasses.fields(ModelConfig)}
        unknown = sorted(set(raw) - known)
        if unknown:
            raise ValueError(f"model config: unknown keys {unknown}")
        return ModelConfig(**raw).validate()


def preset(name: str) -> ModelConfig:
    """The official ESAM-E / ESAM (SAM) sizes and the small test model."""
    if name == "esam-e":
        return ModelConfig().validate()
    if name == "esam":
        return ModelConfig(variant="esam", merge_norm="batch", inst_score_thr=0.25, kmeans_clusters=8).validate()
    if name == "tiny":
        return ModelConfig(variant="tiny", init_dim=8, planes=[8, 16, 16, 32, 32, 16, 16, 16], layers=[1] * 8,
                           d_model=32, num_heads=4, ffn_dim=64, merge_hidden=64, merge_dim=32,
                           num_sem_classes=20, npoint_thr=20).validate()
    raise ValueError(f"unknown preset {name!r} (esam-e, esam, tiny)")
