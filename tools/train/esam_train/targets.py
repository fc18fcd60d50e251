"""Per-frame supervision (paper §3.3): queries are lifted one-to-one from the frame's superpoints (2D masks), so
each query is supervised by the ground-truth instance that covers most of its superpoint's points; no Hungarian
assignment. Instance 0 is stuff / nothing: a superpoint whose majority is 0 supervises a no-object query."""
import dataclasses

import numpy as np
import torch


@dataclasses.dataclass
class FrameTargets:
    sp_instance: np.ndarray      # M: majority instance id of each superpoint (0 = none)
    instances: np.ndarray        # U object instance ids present in the frame (sorted)
    point_masks: torch.Tensor    # U x N float {0, 1}
    sp_masks: torch.Tensor       # U x M float: superpoint belongs to the instance (majority)
    boxes: torch.Tensor          # U x 6 corners of the instance's points in this frame
    semantic: torch.Tensor       # U: semantic class index (class id - 1)
    sp_points: torch.Tensor      # M: points per superpoint (weights of superpoint-level mask IoUs)


def frame_targets(xyz: np.ndarray, superpoints: np.ndarray, instance: np.ndarray, semantic: np.ndarray,
                  num_superpoints: int) -> FrameTargets:
    inst = instance.astype(np.int64)
    K = int(inst.max()) + 1
    counts = np.bincount(superpoints.astype(np.int64) * K + inst, minlength=num_superpoints * K)
    counts = counts.reshape(num_superpoints, K)
    sp_instance = counts.argmax(axis=1)                          # ties: the lower id (stuff first)
    instances = np.array(sorted(set(np.unique(sp_instance).tolist()) - {0}), dtype=np.int64)
    point_masks = torch.from_numpy((inst[None, :] == instances[:, None]).astype(np.float32))
    sp_masks = torch.from_numpy((sp_instance[None, :] == instances[:, None]).astype(np.float32))
    boxes, sem = [], []
    for u in instances:
        p = xyz[inst == u]
        boxes.append(np.concatenate([p.min(axis=0), p.max(axis=0)]))
        sem.append(np.bincount(semantic[inst == u].astype(np.int64)).argmax() - 1)
    boxes = torch.from_numpy(np.array(boxes, dtype=np.float32).reshape(-1, 6))
    sp_points = torch.from_numpy(counts.sum(axis=1).astype(np.float32))
    return FrameTargets(sp_instance, instances, point_masks, sp_masks, boxes, torch.tensor(sem, dtype=torch.int64),
                        sp_points)
