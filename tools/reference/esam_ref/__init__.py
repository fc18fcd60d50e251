"""ESAM per-frame inference in PyTorch, written from ../../shared/spec/esam_inference.md.

The oracle for the Vulkan implementation (every stage is dumped and compared) and the base of training:
modules carry the official state_dict key names, so official checkpoints load with load_state_dict.
"""

import warnings

# torch 1.13 flags scatter_reduce as beta; its amin/amax semantics are what the reference needs.
warnings.filterwarnings("ignore", message="scatter_reduce\\(\\) is in beta")
