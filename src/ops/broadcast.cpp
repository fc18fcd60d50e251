// add_broadcast: out = a + b repeated over leading blocks, recorded as the per-channel shift of
// channel_affine over a viewed as [a.numel() / b.numel(), b.numel()] (x·1 + shift is exactly x + shift).
#include "esam/ops/broadcast.h"

#include <string>

#include "esam/error.h"
#include "esam/ops/elementwise.h"
#include "ops/kernel_util.h"

namespace esam::ops {

using gpu::DType;
using gpu::Tensor;

void add_broadcast(gpu::Recorder& rec, const Tensor& a, const Tensor& b, const Tensor& out) {
  const char* where = "add_broadcast";
  for (const Tensor* t : {&a, &b, &out})
    require(t->dtype == DType::f32, where,
            std::string(t == &a   ? "a"
                        : t == &b ? "b"
                                  : "out") +
                " must be f32, got " + t->describe());
  require(out.shape == a.shape, where, "out " + out.describe() + " must have the shape of a " + a.describe());
  const int64_t n = a.numel(), nb = b.numel();
  if (n == 0) return;
  require(nb > 0 && n % nb == 0, where,
          "a.numel() = " + std::to_string(n) + " must be a multiple of b.numel() = " + std::to_string(nb) + " (a " +
              a.describe() + ", b " + b.describe() + ")");
  const bool same = out.view.buffer() == a.view.buffer() && out.view.offset == a.view.offset;
  require(same || !detail::overlaps(out, a), where, "out must be a itself or not overlap it");
  require(!detail::overlaps(out, b), where, "out must not overlap b");
  Tensor a2 = a, b2 = b, out2 = out;
  a2.shape = out2.shape = {n / nb, nb};
  b2.shape = {nb};
  channel_affine(rec, a2, nullptr, &b2, out2);
}

}  // namespace esam::ops
