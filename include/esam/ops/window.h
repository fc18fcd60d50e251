#pragma once
// Window partition / reverse for windowed attention over channels-last maps, with zero padding at the
// bottom and right up to a multiple of the window (the padded tokens are zeros, as TinyViT pads).
#include "esam/gpu/recorder.h"

namespace esam::ops {

// x [B, H, W, C] → out [B·nh·nw, win·win, C] with nh = ceil(H / win), nw = ceil(W / win); window
// (b, wy, wx) is row b·nh·nw + wy·nw + wx, token ty·win + tx inside it; tokens past H or W are 0.
void window_partition(gpu::Recorder& rec, const gpu::Tensor& x, uint32_t win, const gpu::Tensor& out);

// The inverse, cropped back to H × W, plus an optional residual of out's shape:
// out[b, y, x, c] = windows[window(b, y / win, x / win), (y % win)·win + x % win, c] (+ residual[b, y, x, c]).
// windows [B·nh·nw, win·win, C], out [B, H, W, C]; residual may be null or the same tensor as out.
void window_reverse(gpu::Recorder& rec, const gpu::Tensor& windows, uint32_t win, const gpu::Tensor* residual,
                    const gpu::Tensor& out);

}  // namespace esam::ops
