"""A small safetensors reader/writer: 8-byte little-endian header length, JSON header, raw little-endian data.

Only the dtypes ESAM weights use (F32, I64, plus I32/U8 for completeness). Metadata lives under
"__metadata__" as a string -> string map.
"""
import json
import struct
from typing import Dict, Tuple

import numpy as np

_DTYPES = {"F32": np.dtype("<f4"), "F64": np.dtype("<f8"), "I64": np.dtype("<i8"), "I32": np.dtype("<i4"),
           "U8": np.dtype("u1")}
_NAMES = {v: k for k, v in _DTYPES.items()}


class SafetensorsError(ValueError):
    pass


def write(path: str, tensors: Dict[str, np.ndarray], metadata: Dict[str, str]) -> None:
    header = {}
    if metadata:
        if not all(isinstance(k, str) and isinstance(v, str) for k, v in metadata.items()):
            raise SafetensorsError(f"{path}: metadata must map strings to strings")
        header["__metadata__"] = dict(metadata)
    blobs, offset = [], 0
    for key in sorted(tensors):  # sorted keys: the same tensors always give the same bytes
        arr = np.asarray(tensors[key])
        dt = arr.dtype.newbyteorder("<") if arr.dtype.byteorder == ">" else arr.dtype
        if np.dtype(dt).str not in {d.str for d in _NAMES}:
            raise SafetensorsError(f"{path}: tensor {key!r} has unsupported dtype {arr.dtype}")
        data = np.ascontiguousarray(arr, dtype=np.dtype(dt).newbyteorder("<")).tobytes()
        name = _NAMES[np.dtype(np.dtype(dt).str)]
        header[key] = {"dtype": name, "shape": list(arr.shape), "data_offsets": [offset, offset + len(data)]}
        blobs.append(data)
        offset += len(data)
    text = json.dumps(header, separators=(",", ":")).encode("utf-8")
    text += b" " * ((8 - len(text) % 8) % 8)  # pad so the data starts 8-byte aligned
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(text)))
        f.write(text)
        for b in blobs:
            f.write(b)


def read(path: str) -> Tuple[Dict[str, np.ndarray], Dict[str, str]]:
    with open(path, "rb") as f:
        raw = f.read()
    if len(raw) < 8:
        raise SafetensorsError(f"{path}: file too short for a safetensors header ({len(raw)} bytes)")
    (hlen,) = struct.unpack("<Q", raw[:8])
    if hlen > len(raw) - 8:
        raise SafetensorsError(f"{path}: header length {hlen} exceeds the file size {len(raw)}")
    try:
        header = json.loads(raw[8:8 + hlen].decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise SafetensorsError(f"{path}: header is not valid JSON: {e}") from None
    if not isinstance(header, dict):
        raise SafetensorsError(f"{path}: header is not a JSON object")
    metadata = header.pop("__metadata__", {}) or {}
    if not all(isinstance(k, str) and isinstance(v, str) for k, v in metadata.items()):
        raise SafetensorsError(f"{path}: __metadata__ must map strings to strings")
    data = raw[8 + hlen:]
    tensors = {}
    for key, info in header.items():
        try:
            dtype = _DTYPES[info["dtype"]]
            shape = [int(s) for s in info["shape"]]
            begin, end = (int(o) for o in info["data_offsets"])
        except (KeyError, TypeError, ValueError):
            raise SafetensorsError(f"{path}: tensor {key!r} has a malformed header entry {info!r}") from None
        count = int(np.prod(shape)) if shape else 1
        if any(s < 0 for s in shape) or not (0 <= begin <= end <= len(data)) or end - begin != count * dtype.itemsize:
            raise SafetensorsError(f"{path}: tensor {key!r} has bad offsets {[begin, end]} for shape {shape} "
                                   f"{info['dtype']} (data section {len(data)} bytes)")
        tensors[key] = np.frombuffer(data, dtype=dtype, count=count, offset=begin).reshape(shape).copy()
    return tensors, dict(metadata)
