"""The safetensors reader/writer: round trip, the byte layout, and clear errors on corrupt files."""
import json
import os
import struct
import tempfile
import unittest

import numpy as np

from esam_ref import safetensors_io
from esam_ref.rng import Rng


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


class SafetensorsTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.path = os.path.join(self.dir.name, "t.safetensors")
        rng = Rng(3)
        self.tensors = {"a.kernel": rng.normal((27, 5, 3)).astype(np.float32),
                        "b.bn.num_batches_tracked": np.array(12345, dtype=np.int64),
                        "c.ids": rng.integers(17, 1000).astype(np.int32),
                        "d.mask": (rng.uniform((4, 9)) > 0.5).astype(np.uint8),
                        "e.empty": np.zeros((0, 4), np.float32)}
        self.meta = {"format": "esam-vk-weights", "config": json.dumps({"x": 1})}

    def tearDown(self):
        self.dir.cleanup()

    def test_round_trip(self):
        safetensors_io.write(self.path, self.tensors, self.meta)
        got, meta = safetensors_io.read(self.path)
        self.assertEqual(meta, self.meta)
        self.assertEqual(set(got), set(self.tensors))
        for k, v in self.tensors.items():
            self.assertEqual(got[k].dtype, v.dtype, k)
            self.assertEqual(got[k].shape, v.shape, k)
            np.testing.assert_array_equal(got[k], v)

    def test_byte_layout(self):
        safetensors_io.write(self.path, {"x": np.array([1.5, -2.0], np.float32)}, {"k": "v"})
        raw = read_bytes(self.path)
        (n,) = struct.unpack("<Q", raw[:8])
        header = json.loads(raw[8:8 + n])
        self.assertEqual(header["__metadata__"], {"k": "v"})
        self.assertEqual(header["x"], {"dtype": "F32", "shape": [2], "data_offsets": [0, 8]})
        self.assertEqual(raw[8 + n:], struct.pack("<2f", 1.5, -2.0))

    def test_corrupt_files_are_clear_errors(self):
        safetensors_io.write(self.path, self.tensors, self.meta)
        raw = read_bytes(self.path)
        cases = {"truncated": raw[:-5], "short": raw[:4], "huge header": struct.pack("<Q", 1 << 40) + raw[8:],
                 "not json": raw[:8] + b"{" * (len(raw) - 8)}
        for name, data in cases.items():
            with open(self.path, "wb") as f:
                f.write(data)
            with self.assertRaises(safetensors_io.SafetensorsError, msg=name) as ctx:
                safetensors_io.read(self.path)
            self.assertIn(self.path, str(ctx.exception))


if __name__ == "__main__":
    unittest.main()
