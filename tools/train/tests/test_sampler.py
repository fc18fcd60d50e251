"""Training frame choice: the default keeps the old uniform draws; 'instances' favours multi-object frames."""
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import numpy as np  # noqa: E402

from esam_train import data  # noqa: E402

N = 400   # points per frame


def write_scene(folder, seed, per_frame):
    """A packed scene whose frame f has per_frame[f] instances of 101 points (and one of 100: under the floor)."""
    F = len(per_frame)
    inst = np.zeros((F, N), np.int16)
    for f, n in enumerate(per_frame):
        for k in range(n):
            inst[f, k * 101:(k + 1) * 101] = k + 1
        if n < 3:
            inst[f, 303:403 - 1] = 9          # 99 points: not counted
    np.savez(os.path.join(folder, f"{seed}.npz"), points=np.zeros((F, N, 6), np.float32),
             superpoints=np.zeros((F, N), np.int32), instance=inst, semantic=np.zeros((F, N), np.uint8))


class FrameSamplerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        write_scene(cls.tmp.name, 1, [0, 1, 2, 3])
        write_scene(cls.tmp.name, 2, [2, 0])
        cls.scenes = data.load_scenes(cls.tmp.name, [1, 2])

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_instance_counts_use_the_size_floor(self):
        self.assertEqual(self.scenes[0].instance_counts().tolist(), [0, 1, 2, 3])
        self.assertEqual(self.scenes[1].instance_counts().tolist(), [2, 0])

    def test_uniform_is_the_old_two_draws(self):
        a, b = np.random.default_rng(7), np.random.default_rng(7)
        sampler = data.FrameSampler(self.scenes)
        for clip in (1, 1, 2, 1):
            scene, start = sampler.draw(a, clip)
            old_scene = self.scenes[int(b.integers(len(self.scenes)))]
            self.assertIs(scene, old_scene)
            self.assertEqual(start, int(b.integers(len(old_scene) - clip + 1)))

    def test_instances_follow_the_counts(self):
        sampler = data.FrameSampler(self.scenes, "instances")
        rng = np.random.default_rng(11)
        hits = {}
        draws = 20000
        for _ in range(draws):
            scene, start = sampler.draw(rng, 1)
            hits[(scene.name, start)] = hits.get((scene.name, start), 0) + 1
        weights = {("1.npz", 0): 1, ("1.npz", 1): 1, ("1.npz", 2): 2, ("1.npz", 3): 3, ("2.npz", 0): 2,
                   ("2.npz", 1): 1}   # a frame with no instance counts as 1
        total = sum(weights.values())
        self.assertEqual(set(hits), set(weights))
        for key, w in weights.items():
            self.assertAlmostEqual(hits[key] / draws, w / total, delta=0.015, msg=str(key))

    def test_instances_are_seeded_and_clips_stay_uniform(self):
        sampler = data.FrameSampler(self.scenes, "instances")
        a, b = np.random.default_rng(3), np.random.default_rng(3)
        self.assertEqual([sampler.draw(a, 1)[1] for _ in range(50)], [sampler.draw(b, 1)[1] for _ in range(50)])
        rng = np.random.default_rng(5)
        for _ in range(200):
            scene, start = sampler.draw(rng, 2)
            self.assertTrue(0 <= start <= len(scene) - 2)

    def test_bad_arguments(self):
        with self.assertRaises(ValueError):
            data.FrameSampler(self.scenes, "by-size")
        with self.assertRaises(ValueError):
            data.FrameSampler([], "uniform")


if __name__ == "__main__":
    unittest.main()
