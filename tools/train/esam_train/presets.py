"""Size presets of the trained models (members of the ESAM family: the same code paths as ESAM-E)."""
import dataclasses

from esam_ref.config import ModelConfig

# "small": about 2 frames/s on lavapipe at 20,000 points and trainable on 2 CPU cores in about an hour.
# 15 semantic classes = esam synth's class ids 1..15 (gt/classes.json).
SMALL = dict(variant="esam-e-small", init_dim=16, planes=[16, 32, 48, 64, 48, 32, 32, 32], layers=[1] * 8,
             d_model=64, num_heads=4, ffn_dim=128, merge_hidden=128, merge_dim=64, num_sem_classes=15)
PRESETS = {
    "small": SMALL,
    # "small" with superpoint-level masks at every decoder level (the last level's masks are broadcast to the
    # points): masks follow the 2D masks' boundaries, and training skips the Q x N point-level logits.
    "small-sp": dict(SMALL, variant="esam-e-small-sp", mask_pred_mode=["SP", "SP", "SP", "SP"]),
    "micro": dict(variant="esam-e-micro", init_dim=8, planes=[8, 16, 16, 32, 32, 16, 16, 16], layers=[1] * 8,
                  d_model=32, num_heads=4, ffn_dim=64, merge_hidden=64, merge_dim=32, num_sem_classes=15),
}


def make_config(preset: str, pooling: str = "geometric") -> ModelConfig:
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r} ({sorted(PRESETS)})")
    cfg = ModelConfig(**PRESETS[preset])
    if pooling != "geometric":
        cfg = dataclasses.replace(cfg, pooling=pooling)
    return cfg.validate()
