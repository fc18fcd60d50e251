"""A deterministic synthetic RGB test image (no external data): a lit floor / wall, a few solid objects
with soft shading and mild sensor noise, so a trained mask model finds real regions in it."""
import numpy as np

from esam_ref.rng import Rng


def test_image(width: int = 640, height: int = 480, seed: int = 7) -> np.ndarray:
    """[height, width, 3] uint8."""
    y, x = np.mgrid[0:height, 0:width].astype(np.float64)
    u, v = x / width, y / height
    img = np.empty((height, width, 3))
    horizon = 0.62
    wall = np.array([205.0, 196.0, 180.0]) * (0.85 + 0.15 * u)[..., None]
    floor = np.array([120.0, 92.0, 70.0]) * (0.7 + 0.3 * v)[..., None]
    img[:] = np.where((v < horizon)[..., None], wall, floor)
    # A window on the wall, a box, a ball and a tall cylinder-like panel.
    win = (np.abs(u - 0.22) < 0.11) & (np.abs(v - 0.28) < 0.14)
    img[win] = np.array([150.0, 190.0, 235.0]) * (1.0 - 0.2 * v[win])[..., None]
    box = (np.abs(u - 0.55) < 0.12) & (v > 0.48) & (v < 0.80)
    img[box] = np.array([40.0, 110.0, 60.0]) * (0.8 + 0.4 * (u[box] - 0.43))[..., None]
    ball = (u - 0.80) ** 2 * (width / height) ** 2 + (v - 0.78) ** 2 < 0.085 ** 2
    shade = np.clip(1.1 - 4.0 * np.hypot(u - 0.78, v - 0.74), 0.3, 1.1)
    img[ball] = np.array([200.0, 50.0, 40.0]) * shade[ball][..., None]
    panel = (np.abs(u - 0.90) < 0.04) & (v > 0.10) & (v < 0.60)
    img[panel] = np.array([60.0, 60.0, 75.0])
    noise = Rng(seed).normal((height, width, 3), std=3.0)
    return np.clip(np.round(img + noise), 0, 255).astype(np.uint8)


def prompt_grid(width: int, height: int, per_side: int = 4) -> np.ndarray:
    """[per_side², 2] (x, y) cell centres in original pixels, row by row."""
    c = (np.arange(per_side) + 0.5) / per_side
    return np.array([[cx * width, cy * height] for cy in c for cx in c], np.float32)
