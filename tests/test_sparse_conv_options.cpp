// The sparse conv's code paths picked through ContextOptions::tuning (docs/tuning.md) rather than the
// environment: a context with the GPU paths forced (pair lists from the pre-pass dispatch, partial sums read
// through the SSBO) gives the same bits as the default context, and both match the reference.
#include <random>

#include "esam/sparse/conv.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/sparse_conv_ref.h"

using namespace esam;
using gpu::DType;

namespace {

struct ConvData {
  uint32_t n_in = 300, n_out = 260, volume = 27, cin = 16, cout = 32;
  std::vector<float> in, w;
  std::vector<int32_t> nbr;
};

ConvData make_data() {
  ConvData d;
  d.in = test::random_floats(size_t(d.n_in) * d.cin, 41);
  d.w = test::random_floats(size_t(d.volume) * d.cin * d.cout, 42);
  std::mt19937 rng(43);
  std::uniform_int_distribution<int32_t> row(0, int32_t(d.n_in) - 1);
  std::bernoulli_distribution present(0.4);
  d.nbr.resize(size_t(d.n_out) * d.volume);
  for (auto& j : d.nbr) j = present(rng) ? row(rng) : -1;
  return d;
}

std::vector<float> run_conv(gpu::Context& ctx, const ConvData& d) {
  gpu::Arena arena(ctx, "conv options test", gpu::MemoryKind::device, 8ull << 20);
  auto upload = [&](DType dt, gpu::Shape shape, const void* data, size_t bytes) {
    gpu::Tensor t = arena.tensor(dt, shape);
    ctx.upload(t, data, bytes);
    return t;
  };
  sparse::KernelMap map;
  map.volume = d.volume;
  map.n_in = d.n_in;
  map.n_out = d.n_out;
  map.neighbors = upload(DType::i32, {d.n_out, d.volume}, d.nbr.data(), d.nbr.size() * 4);
  const gpu::Tensor in = upload(DType::f32, {d.n_in, d.cin}, d.in.data(), d.in.size() * 4);
  const gpu::Tensor w = upload(DType::f32, {d.volume, d.cin, d.cout}, d.w.data(), d.w.size() * 4);
  const gpu::Tensor out = arena.tensor(DType::f32, {d.n_out, d.cout});
  gpu::Recorder rec(ctx);
  sparse::sparse_conv(rec, in, map, w, out, {});
  rec.run();
  std::vector<float> got(size_t(d.n_out) * d.cout);
  ctx.download(out, got.data(), got.size() * 4);
  return got;
}

}  // namespace

TEST(KernelSparseConv, TuningOptionsPickTheGpuPaths) {
  const ConvData d = make_data();
  const std::vector<float> base = run_conv(test::ctx(), d);
  gpu::ContextOptions o = gpu::ContextOptions::from_env();
  o.quiet = true;
  o.tuning.spconv_no_out_texel = true;
  o.tuning.spconv_no_own_lists = true;
  gpu::Context gpu_paths(o);
  const std::vector<float> forced = run_conv(gpu_paths, d);
  EXPECT_EQ(gpu_paths.validation_errors(), 0u);
  test::expect_equal(forced, base, "GPU paths against the default context");
  const auto want =
      ref::sparse_conv(d.in, &d.nbr, d.w, d.n_out, d.volume, d.cin, d.cout, nullptr, nullptr, nullptr, false);
  test::expect_close(base, want, 1e-6, "default context");
}
