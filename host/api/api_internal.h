#pragma once
// What the public handles hold (esam/device.h, esam/recording.h): the library's own objects behind them.
#include <memory>

#include "esam/device.h"
#include "esam/gpu/context.h"
#include "esam/recording.h"
#include "io/sequence.h"
#include "pipeline/mask_source.h"

namespace esam {

struct Device::Impl {
  std::unique_ptr<gpu::Context> ctx;
  DeviceInfo info;
  uint32_t validation_errors_seen = 0;  // validation errors already turned into esam::Error
};

struct Recording::Impl {
  io::Sequence seq;
  std::unique_ptr<pipeline::MaskSource> masks;  // the recording's own mask folder (null: none)
};

// Throws esam::Error when the validation layer reported errors since the last check (validation on).
void check_validation(Device::Impl& device, const char* where);

io::Intrinsics to_io(const Intrinsics& K);
Intrinsics from_io(const io::Intrinsics& K);

}  // namespace esam
