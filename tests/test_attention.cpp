// Strided multi-head attention vs the naive reference: TinyViT's packed q|k|v windows with a bias table,
// the decoder's shared keys (zero batch stride), long key and query lists, the scalar path (head dims and
// offsets not multiples of 4), untouched gaps in out, and argument errors.
#include <cmath>

#include "esam/ops/attention.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/attention_ref.h"

using namespace esam;
using gpu::DType;

namespace {

struct Layout {
  uint32_t off, batch_stride, row_stride, head_stride;
};

struct Case {
  uint32_t batch, heads, queries, keys, head_dim;
  Layout q, k, v, o;
  size_t q_size, k_size, v_size, o_size;  // elements of each tensor (q, k, v may share one tensor: k_size 0)
  bool shared_qkv = false, bias = false;
};

size_t extent(const Layout& l, const Case& c, uint32_t rows) {
  return size_t(l.off) + size_t(c.batch - 1) * l.batch_stride + size_t(rows - 1) * l.row_stride +
         size_t(c.heads - 1) * l.head_stride + c.head_dim;
}

void run_case(Case c, uint32_t seed, const std::string& what) {
  if (!c.q_size) c.q_size = extent(c.q, c, c.queries);
  if (c.shared_qkv) {
    c.q_size = std::max({c.q_size, extent(c.k, c, c.keys), extent(c.v, c, c.keys)});
  } else {
    if (!c.k_size) c.k_size = extent(c.k, c, c.keys);
    if (!c.v_size) c.v_size = extent(c.v, c, c.keys);
  }
  if (!c.o_size) c.o_size = extent(c.o, c, c.queries);
  auto qd = test::random_floats(c.q_size, seed, -2.f, 2.f);
  auto kd = c.shared_qkv ? qd : test::random_floats(c.k_size, seed + 1, -2.f, 2.f);
  auto vd = c.shared_qkv ? qd : test::random_floats(c.v_size, seed + 2);
  auto od = test::random_floats(c.o_size, seed + 3, 5.f, 6.f);  // gaps in out must keep these
  auto bd = test::random_floats(size_t(c.heads) * c.queries * c.keys, seed + 4, -3.f, 3.f);
  auto Q = test::upload(DType::f32, {int64_t(qd.size())}, qd);
  auto K = c.shared_qkv ? Q : test::upload(DType::f32, {int64_t(kd.size())}, kd);
  auto V = c.shared_qkv ? Q : test::upload(DType::f32, {int64_t(vd.size())}, vd);
  auto O = test::upload(DType::f32, {int64_t(od.size())}, od);
  auto Bias = test::upload(DType::f32, {c.heads, c.queries, c.keys}, bd);
  auto op = [](const gpu::Tensor& t, const Layout& l) {
    return ops::AttentionOperand{&t, l.off, l.batch_stride, l.row_stride, l.head_stride};
  };
  ops::AttentionArgs a;
  a.batch = c.batch, a.heads = c.heads, a.queries = c.queries, a.keys = c.keys, a.head_dim = c.head_dim;
  a.scale = float(1.0 / std::sqrt(double(c.head_dim)));
  a.bias = c.bias ? &Bias : nullptr;
  gpu::Recorder rec(test::ctx());
  ops::attention(rec, op(Q, c.q), op(K, c.k), op(V, c.v), op(O, c.o), a);
  rec.run();
  std::vector<double> want(od.begin(), od.end());
  auto view = [](const std::vector<float>& d, const Layout& l) {
    return ref::AttentionView{&d, l.off, l.batch_stride, l.row_stride, l.head_stride};
  };
  ref::attention(view(qd, c.q), view(kd, c.k), view(vd, c.v), view(od, c.o), want, c.batch, c.heads, c.queries, c.keys,
                 c.head_dim, double(a.scale), c.bias ? &bd : nullptr);
  test::expect_close(test::download<float>(O), want, 1e-6, what);
}

// TinyViT window attention: windows × N tokens, the qkv GEMM output [windows, N, heads·3·hd] with
// [q | k | v] per head, out [windows, N, heads·hd], a bias table [heads, N, N].
Case packed_qkv(uint32_t windows, uint32_t N, uint32_t heads, uint32_t hd, bool bias) {
  const uint32_t row = heads * 3 * hd;
  Case c{windows,
         heads,
         N,
         N,
         hd,
         {0, N * row, row, 3 * hd},
         {hd, N * row, row, 3 * hd},
         {2 * hd, N * row, row, 3 * hd},
         {0, N * heads * hd, heads * hd, hd},
         0,
         0,
         0,
         0,
         true,
         bias};
  return c;
}

// The decoder's cross attention: per-prompt queries [batch, queries, heads·hd]; keys/values shared by all
// prompts (batch stride 0) in separate tensors [keys, heads·hd].
Case shared_keys(uint32_t batch, uint32_t queries, uint32_t keys, uint32_t heads, uint32_t hd) {
  const uint32_t D = heads * hd;
  Case c{batch,
         heads,
         queries,
         keys,
         hd,
         {0, queries * D, D, hd},
         {0, 0, D, hd},
         {0, 0, D, hd},
         {0, queries * D, D, hd},
         0,
         0,
         0,
         0,
         false,
         false};
  return c;
}

}  // namespace

TEST(KernelAttention, PackedQkvWindowsWithBiasTable) {
  run_case(packed_qkv(3, 49, 2, 8, true), 1, "49 tokens, hd 8");
  run_case(packed_qkv(2, 49, 3, 32, true), 2, "49 tokens, hd 32");
  run_case(packed_qkv(1, 196, 2, 32, true), 3, "196 tokens, hd 32");
  run_case(packed_qkv(2, 25, 2, 64, true), 4, "25 tokens, hd 64");
  run_case(packed_qkv(2, 13, 3, 16, false), 5, "no bias");
}

TEST(KernelAttention, SharedKeysWithZeroBatchStride) {
  run_case(shared_keys(5, 7, 300, 2, 16), 10, "token to image, hd 16");
  run_case(shared_keys(3, 7, 129, 3, 32), 11, "token to image, hd 32");
  run_case(shared_keys(2, 300, 7, 2, 16), 12, "image to token");
  run_case(shared_keys(4, 1, 5, 1, 4), 13, "one query");
  run_case(shared_keys(2, 9, 1, 2, 8), 14, "one key");
}

TEST(KernelAttention, LongKeyAndQueryLists) {
  run_case(shared_keys(1, 7, 4096, 2, 32), 20, "4096 keys, hd 32");
  run_case(shared_keys(1, 3, 4096, 1, 64), 21, "4096 keys, hd 64");
  run_case(shared_keys(1, 4096, 7, 2, 16), 22, "4096 queries");
}

TEST(KernelAttention, ScalarPathOddHeadDimsAndOffsets) {
  // Head dims not multiples of 4, and an odd offset with hd 8: R32F fetches and scalar stores.
  for (uint32_t hd : {1u, 3u, 5u, 13u, 63u})
    run_case(packed_qkv(2, 11, 2, hd, true), 30 + hd, "hd " + std::to_string(hd));
  Case c = shared_keys(2, 6, 19, 2, 8);
  c.q.off = 1, c.k.off = 3, c.v.off = 2, c.o.off = 5;
  run_case(c, 40, "odd offsets");
}

TEST(KernelAttention, OutputGapsAreUntouched) {
  // out rows with padding between heads and rows: only the addressed elements change.
  Case c = shared_keys(2, 5, 17, 3, 8);
  c.o = {4, 5 * 40 + 8, 40, 12};
  run_case(c, 50, "padded out rows");
  Case s = c;
  s.o = {3, 5 * 41 + 1, 41, 13};  // same, scalar path
  run_case(s, 51, "padded out rows, scalar");
}

TEST(KernelAttention, EmptyIsANoOp) {
  Case c = shared_keys(2, 0, 5, 2, 8);
  c.q_size = c.o_size = 16;
  run_case(c, 60, "no queries");
}

TEST(KernelAttention, ArgumentErrorsAreClear) {
  auto T = test::arena().tensor(DType::f32, {7, 32});
  auto O = test::arena().tensor(DType::f32, {7, 32});
  auto Small = test::arena().tensor(DType::f32, {6, 32});
  auto Bias = test::arena().tensor(DType::f32, {2, 7, 6});
  auto I = test::arena().tensor(DType::i32, {7, 32});
  ops::AttentionOperand q{&T, 0, 0, 32, 16}, o{&O, 0, 0, 32, 16};
  ops::AttentionArgs a;
  a.heads = 2, a.queries = 7, a.keys = 7, a.head_dim = 16;
  gpu::Recorder rec(test::ctx());
  auto bad = a;
  bad.head_dim = 65;
  test::expect_error([&] { ops::attention(rec, q, q, q, o, bad); }, "head_dim must be in [1, 64]");
  test::expect_error([&] { ops::attention(rec, q, q, q, {&Small, 0, 0, 32, 16}, a); }, "out f32[6, 32] is too small");
  test::expect_error([&] { ops::attention(rec, q, {&T, 1, 0, 32, 16}, q, o, a); }, "k f32[7, 32] is too small");
  test::expect_error([&] { ops::attention(rec, q, q, q, {&T, 0, 0, 32, 16}, a); }, "out must not overlap q");
  test::expect_error([&] { ops::attention(rec, {&I, 0, 0, 32, 16}, q, q, o, a); }, "q must be f32");
  test::expect_error([&] { ops::attention(rec, q, q, {}, o, a); }, "v has no tensor");
  bad = a;
  bad.bias = &Bias;
  test::expect_error([&] { ops::attention(rec, q, q, q, o, bad); },
                     "bias must be f32 [heads, queries, keys] = [2, 7, 7]");
  bad = a;
  bad.keys = 0;
  test::expect_error([&] { ops::attention(rec, q, q, q, o, bad); }, "keys must be >= 1");
}
