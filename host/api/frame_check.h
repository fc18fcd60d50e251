#pragma once
// A public Frame (views into the caller's buffers) checked and turned into the pipeline's types.
#include <string>
#include <vector>

#include "esam/types.h"
#include "io/sequence.h"
#include "pipeline/mask_source.h"

namespace esam::api {

// The frame's depth and colour as RgbdImages (copied: the caller may reuse its buffers), the colour resized
// to the depth's size when it differs (a notice says so). Throws esam::Error on a null depth, sizes ≤ 0 or
// beyond kMaxPixels, colour of another aspect ratio, bad intrinsics or depth scale, both mask forms. An empty
// depth is no error here: the frame comes back skipped.
io::RgbdImages frame_images(const Frame& frame, std::vector<std::string>& notices);

// The frame's masks (either form) as a MaskSet over the caller's buffers: valid while they are.
// A label image becomes one mask per distinct label > 0, in ascending label order.
pipeline::MaskSet frame_masks(const Frame& frame);

inline constexpr long long kMaxPixels = 1LL << 26;  // 64 megapixels: far above any depth sensor

}  // namespace esam::api
