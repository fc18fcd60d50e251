"""A counter-based splitmix64 generator: the same seed gives the same numbers on every machine and version
(unlike library RNGs), so weights and fixtures regenerate bit-identically."""
import numpy as np

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


def _mix(z: np.ndarray) -> np.ndarray:
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


class Rng:
    def __init__(self, seed: int):
        self.state = np.uint64(seed & 0xFFFFFFFFFFFFFFFF)

    def bits(self, n: int) -> np.ndarray:
        with np.errstate(over="ignore"):
            counters = self.state + (np.arange(1, n + 1, dtype=np.uint64) * _GOLDEN)
            self.state = self.state + np.uint64(n) * _GOLDEN
            return _mix(counters)

    def uniform(self, shape, lo: float = 0.0, hi: float = 1.0) -> np.ndarray:
        n = int(np.prod(shape)) if shape != () else 1
        u = (self.bits(n) >> np.uint64(11)).astype(np.float64) * (1.0 / (1 << 53))
        return (lo + (hi - lo) * u).reshape(shape)

    def normal(self, shape, std: float = 1.0) -> np.ndarray:
        n = int(np.prod(shape)) if shape != () else 1
        u1 = self.uniform((n,))
        u2 = self.uniform((n,))
        z = np.sqrt(-2.0 * np.log1p(-u1)) * np.cos(2.0 * np.pi * u2)  # Box-Muller; 1 - u1 is in (0, 1]
        return (std * z).reshape(shape)

    def integers(self, n: int, hi: int) -> np.ndarray:
        """n integers uniform in [0, hi)."""
        return (self.bits(n) % np.uint64(hi)).astype(np.int64)

    def permutation(self, n: int) -> np.ndarray:
        return np.argsort(self.uniform((n,)), kind="stable")
