"""The SAM architecture as recorded in a weights file's "architecture" metadata (JSON, keys as in the contract)."""
import dataclasses
import json
from typing import List


@dataclasses.dataclass(frozen=True)
class DecoderConfig:
    transformer_dim: int = 256
    depth: int = 2
    num_heads: int = 8
    mlp_dim: int = 2048
    attention_downsample: int = 2
    num_multimask_outputs: int = 3
    iou_head_depth: int = 3
    iou_head_hidden_dim: int = 256

    @property
    def num_mask_tokens(self) -> int:
        return self.num_multimask_outputs + 1


@dataclasses.dataclass(frozen=True)
class SamConfig:
    img_size: int = 1024
    in_chans: int = 3
    embed_dims: List[int] = (64, 128, 160, 320)
    depths: List[int] = (2, 2, 6, 2)
    num_heads: List[int] = (2, 4, 5, 10)
    window_sizes: List[int] = (7, 7, 14, 7)
    mlp_ratio: float = 4.0
    mbconv_expand_ratio: float = 4.0
    downsample_strides: List[int] = (2, 2, 1)
    neck_dim: int = 256
    layer_norm_eps: float = 1e-5
    layer_norm2d_eps: float = 1e-6
    decoder: DecoderConfig = DecoderConfig()

    @property
    def grid(self) -> int:
        """Side of the image-embedding grid."""
        return self.img_size // 16

    def validate(self) -> "SamConfig":
        errs = []
        if any(len(v) != 4 for v in (self.embed_dims, self.depths, self.num_heads, self.window_sizes)):
            errs.append("embed_dims, depths, num_heads and window_sizes need 4 entries")
        if len(self.downsample_strides) != 3:
            errs.append("downsample_strides needs 3 entries")
        for L in range(1, 4):
            if self.embed_dims[L] % self.num_heads[L]:
                errs.append(f"embed_dims[{L}] not a multiple of num_heads[{L}]")
        stride = 4
        for s in self.downsample_strides:
            stride *= s
        if stride != 16 or self.img_size % 16:
            errs.append(f"the encoder must reduce by 16 (img_size {self.img_size}, total stride {stride})")
        d = self.decoder
        if self.neck_dim != d.transformer_dim:
            errs.append("neck_dim must equal decoder.transformer_dim")
        internal = d.transformer_dim // d.attention_downsample
        if d.transformer_dim % 8 or internal % d.num_heads or d.transformer_dim % d.num_heads:
            errs.append("decoder dims must divide by 8, the heads and the attention downsample")
        if errs:
            raise ValueError("bad SAM architecture: " + "; ".join(errs))
        return self

    def to_json(self) -> str:
        d = dataclasses.asdict(self)
        for k in ("embed_dims", "depths", "num_heads", "window_sizes", "downsample_strides"):
            d[k] = [int(v) for v in d[k]]
        return json.dumps(d, separators=(", ", ":"))

    @staticmethod
    def from_json(text: str) -> "SamConfig":
        d = json.loads(text)
        dec = DecoderConfig(**d.pop("decoder"))
        for k in ("embed_dims", "depths", "num_heads", "window_sizes", "downsample_strides"):
            d[k] = tuple(int(v) for v in d[k])
        return SamConfig(decoder=dec, **d).validate()


MINISAM = SamConfig()

# A random-weights model of the same architecture, small enough for a committed fixture. Every TinyViT stage
# pads its windows: 16 -> 21 (window 7), 8 -> 14 (window 14), 8 -> 14 (window 7).
TINY = SamConfig(img_size=128, embed_dims=(16, 32, 40, 48), depths=(1, 2, 1, 1), num_heads=(1, 2, 1, 3),
                 window_sizes=(7, 7, 14, 7), neck_dim=32,
                 decoder=DecoderConfig(transformer_dim=32, depth=2, num_heads=2, mlp_dim=64, attention_downsample=2,
                                       num_multimask_outputs=3, iou_head_depth=3, iou_head_hidden_dim=32))
