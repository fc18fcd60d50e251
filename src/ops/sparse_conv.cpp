// Sparse convolution op: argument checks, register-block choice and the dispatch of one of three kernels:
// shaders/sparse_conv_rows.comp for few input channels (the 5³ input conv), shaders/sparse_conv_tiles.comp for
// maps with a tile plan (small up-sampling maps, see esam/sparse/sparse_tile_plan.h), else
// shaders/sparse_conv.comp (per-offset pair lists from shaders/sparse_conv_pairs.comp).
#include "esam/sparse/conv.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "ops/flat_grid.h"
#include "ops/kernel_util.h"

namespace esam::sparse {

using gpu::DType;
using gpu::Tensor;

namespace {

struct ConvPush {
  uint32_t n_out, cin, cout, volume, pool;
};

struct TilesPush {
  uint32_t n_out, cin, cout, volume, part, part_volume;
};

struct RowsPush {
  uint32_t n_out, cout, volume;  // Cin is a specialisation constant of the row kernel
};

struct PairsPush {
  uint32_t n_out, volume, blocks, identity, pool;
};

// Register block, tuned on lavapipe. Developer overrides for tuning sweeps (0 = automatic).
uint32_t tune(const char* name, uint32_t dflt) {
  const char* v = std::getenv(name);
  return v ? uint32_t(std::strtoul(v, nullptr, 10)) : dflt;
}
const uint32_t kPool = tune("ESAM_SPCONV_POOL", 0);           // output rows per invocation (P)
const uint32_t kPoolStart = tune("ESAM_SPCONV_POOL_START", 0);  // largest automatic pool (0: by shape)
const uint32_t kSlots = tune("ESAM_SPCONV_SLOTS", 12);        // pairs per register block (S)
const uint32_t kCol4 = tune("ESAM_SPCONV_COL4", 0);           // 4-column groups per invocation (TN4)
const uint32_t kMaxLanes = tune("ESAM_SPCONV_LANES", 16);     // most lanes along Cout per workgroup
const uint32_t kUnroll = tune("ESAM_SPCONV_UNROLL", 0);       // 4-channel steps per Cin loop iteration
const uint32_t kRowGroups = tune("ESAM_SPCONV_WG_ROWS", 1);   // row pools per workgroup (>1 for real GPUs)
const uint32_t kMinGroups = tune("ESAM_SPCONV_MIN_GROUPS", 0);  // keep at least this many workgroups
const uint32_t kRest = std::max(1u, tune("ESAM_SPCONV_REST", 4));  // pairs per group after the whole groups of S
const uint32_t kTile = std::max(1u, tune("ESAM_SPCONV_TILE", 12));    // rows per tile (planned maps)
const bool kNoPlan = tune("ESAM_SPCONV_NO_PLAN", 0) != 0;             // planned maps take the pair-list kernel
const bool kNoSingle = tune("ESAM_SPCONV_NO_SINGLE", 0) != 0;  // one-pair-per-row maps accumulate like others
const bool kNoOutTexel = tune("ESAM_SPCONV_NO_OUT_TEXEL", 0) != 0;  // CPU drivers read partial sums as SSBO too
const bool kNoOwnLists = tune("ESAM_SPCONV_NO_OWN_LISTS", 0) != 0;  // CPU drivers build pair lists in a pre-pass too
const bool kNoSubgroupSync = tune("ESAM_SPCONV_NO_SUBGROUP_SYNC", 0) != 0;  // OWN_LISTS meet at barrier()
constexpr uint32_t kPairsWorkgroup = 64;
// The row kernel takes convs of at most this many input channels (ESAM's only one is the 5³ input conv on
// RGB): R rows x 4·TN4 columns per invocation, lanes along rows. On lavapipe (`esam bench spconv`, conv0,
// Cout = 32) R = 2 / 4 / 8 / 16 gave 18.6 / 13.2 / 10.6-11.1 / 10.0 ms: CPU drivers take 8; GPUs take 2, for
// more threads in flight (untuned: no GPU measured).
const uint32_t kRowsMaxCin = tune("ESAM_SPCONV_ROWS_MAX_CIN", 4);
const uint32_t kRowsPerLane = tune("ESAM_SPCONV_ROWS_R", 0);
constexpr uint32_t kRowsWorkgroup = 64;

struct Block {
  uint32_t pool, slots, rest, col4, lanes, unroll;
};

// llvmpipe ends every loop of an invocation once 65535 loop iterations have run in total (gallivm's
// LP_MAX_TGSI_LOOP_ITERATIONS, shared by all loops; leaving a loop counts as one), and the result is then
// silently wrong. Worst case (every pair present) of the kernel's count, kept under the limit with margin.
uint64_t loop_iterations(uint64_t volume, uint64_t cin, const Block& b) {
  const uint64_t steps = (cin + 4 * b.unroll - 1) / (4 * b.unroll);
  // Per k: whole groups of S pairs, then at most ceil((S - 1) / R) groups of R, each a Cin loop.
  const uint64_t groups = b.pool / b.slots + (b.slots - 1 + b.rest - 1) / b.rest;
  return 2 * (b.pool + 1) + volume * (2 + (groups + 2) * (steps + 2));
}
constexpr uint64_t kLoopBudget = 60000;

// A kernel whose worst-case loop count would pass llvmpipe's limit is refused on CPU drivers.
void require_loop_budget(bool cpu, uint64_t iterations, const char* where, const std::string& what) {
  require(!cpu || iterations <= kLoopBudget, where, what + " exceeds the loop budget of the CPU driver");
}

// Lanes span Cout and share rows; wider column blocks amortise each input fetch over more FMAs, the lane
// count follows from Cout so that few lanes idle. A large pool keeps the partly filled last slot group of
// each k rare; it shrinks for small layers (parallelism) and for the loop budget.
// CPU drivers want a few workgroups per core, GPUs thousands of invocations in flight.
Block choose_block(bool cpu, uint64_t n_out, uint64_t cin, uint64_t cout, uint64_t volume) {
  // Under 256 output rows CPU drivers take 2 workgroups, one per lavapipe thread, not 4: pools of 32 rows
  // leave each offset about one slot group of pairs (interleaved `bench spconv`, 5 rounds: conv4p8s2 0.355 ->
  // 0.309 ms, block4 (first) 2.35 -> 2.15 ms; the 392- and 1,305-row layers were slower or unchanged with 2).
  const uint64_t cpu_groups = n_out < 256 ? 2 : 4;
  const uint64_t min_groups = kMinGroups ? kMinGroups : cpu ? cpu_groups : 2048;
  Block b;
  const uint32_t groups = uint32_t((cout + 3) / 4);
  // 16 columns per lane from Cout = 128 up (interleaved `bench spconv` runs: block5/6 convs 25-35 % faster
  // than with 8), 12 for Cout = 96, else 8.
  b.col4 = kCol4                                 ? kCol4
           : groups % 4 == 0 && groups >= 32    ? 4
           : groups % 3 == 0 && groups >= 24    ? 3
           : groups >= 8                        ? 2
                                                : 1;
  b.col4 = std::min(b.col4, groups);
  b.lanes = std::clamp<uint32_t>((groups + b.col4 - 1) / b.col4, 1, std::max(1u, kMaxLanes));
  b.slots = std::max(1u, kSlots);
  b.rest = std::min(b.slots, kRest);
  const uint32_t cin4 = uint32_t((cin + 3) / 4);
  // 16 input channels per Cin step where there are few columns per lane (col4 <= 2, Cout <= 64), 8 otherwise:
  // with 8 (interleaved `bench spconv`) the Cin = 32 / 64 layers ran 4-12 % slower, and with 16 at col4 = 4
  // the Cout >= 128 layers 5-10 % slower (twice the weight registers).
  b.unroll = std::min<uint32_t>(kUnroll ? kUnroll : cin4 % 4 == 0 && b.col4 <= 2 ? 4 : cin4 % 2 == 0 ? 2 : 1, cin4);
  const uint64_t col_groups = ops::detail::ceil_div(cout, 4ull * b.col4 * b.lanes);
  // Maps with few pairs per output row (the stride-2 K = 2 maps: one pair of 8 offsets per fine voxel) and
  // inputs with few channels (the 5³ input conv: one Cin step per slot group) want larger pools, so that each
  // k's list fills whole slot groups (`esam bench spconv`, interleaved runs: conv0 -30 %, the transposed
  // convs -25 %). So do the 3³ layers of at least 1,024 rows: pools from 800 (then 327-649 rows once halved to
  // 4 workgroups and equalised) instead of 128: medians of 4 runs each in ABBA order, block2 -8 to -13 %, the
  // adapter -15 %, block6 -8 to -11 %, block7 -7 to -12 %, block8 -6 to -11 % (unchanged layers moved 0-9 %);
  // smaller 3³ layers keep 128 (400 there made block4 28 % slower). The K = 2 maps of at least 1,024 rows
  // start from 800 too (interleaved runs: convtr7p2s2 -10 %, convtr6p4s2 ~-5 %, the down-sampling convs of
  // that size unchanged).
  b.pool = kPool         ? kPool
           : kPoolStart  ? kPoolStart
           : cin < 16    ? 256
           : n_out >= 1024 ? 800
           : volume == 8 ? 256
                         : 128;
  while (!kPool && b.pool > b.slots && ops::detail::ceil_div(n_out, b.pool) * col_groups < min_groups) b.pool /= 2;
  while (b.pool > b.slots && loop_iterations(volume, cin, b) > kLoopBudget) b.pool /= 2;
  while (b.unroll < 8 && loop_iterations(volume, cin, b) > kLoopBudget) b.unroll *= 2;
  // Small layers end up with small pools, whose few pairs per k fill only part of a 12-pair block:
  // fewer slots then waste fewer FMAs (measured with `esam bench spconv`: +25–40 % at strides 8–16,
  // while the large stride-1/2 layers keep 12).
  if (!std::getenv("ESAM_SPCONV_SLOTS")) b.slots = std::min(b.slots, std::max(4u, b.pool / 2));
  b.rest = std::min(b.slots, kRest);
  // Equal pools. CPU drivers hand workgroups to their threads one at a time, so a dispatch of a few workgroups
  // ends with its slowest thread: 392 rows in pools of 128 are 3 full workgroups and one of 8, i.e. two rounds
  // on 2 threads for 1.5 rounds of work. Few workgroups are therefore rounded up to a multiple of 4 (1, 2 and 4
  // threads divide it; of 2 for the smallest layers, above) and the rows spread evenly over them; the pool only
  // shrinks, so the loop budget holds.
  if (!kPool && n_out > 0) {
    uint64_t blocks = ops::detail::ceil_div(n_out, b.pool);
    if (cpu && blocks * col_groups < 32) blocks = std::min<uint64_t>(n_out, (blocks + cpu_groups - 1) / cpu_groups * cpu_groups);
    b.pool = uint32_t(ops::detail::ceil_div(n_out, blocks));
  }
  return b;
}

void check_f32(const Tensor& t, const char* what) {
  require(t.dtype == DType::f32, "sparse_conv", std::string(what) + " must be f32, got " + t.describe());
}

}  // namespace

void sparse_conv(gpu::Recorder& rec, const Tensor& in_feats, const KernelMap& map, const Tensor& weight,
                 const Tensor& out_feats, const ConvEpilogue& epi) {
  const char* where = "sparse_conv";
  check_f32(in_feats, "in_feats");
  check_f32(weight, "weight");
  check_f32(out_feats, "out_feats");
  require(in_feats.shape.size() == 2 && out_feats.shape.size() == 2, where,
          "in_feats and out_feats must be 2-D, got " + in_feats.describe() + " and " + out_feats.describe());
  const uint64_t n_in = uint64_t(in_feats.shape[0]), cin = uint64_t(in_feats.shape[1]);
  const uint64_t n_out = uint64_t(out_feats.shape[0]), cout = uint64_t(out_feats.shape[1]);
  require(cin >= 1 && cout >= 1, where, "channel counts must be >= 1");
  require(map.n_in == n_in && map.n_out == n_out, where,
          "kernel map (n_in " + std::to_string(map.n_in) + ", n_out " + std::to_string(map.n_out) + ") does not match " +
              in_feats.describe() + " -> " + out_feats.describe());
  const uint64_t volume = map.volume;
  if (map.identity) {
    require(volume == 1 && n_in == n_out, where, "an identity map needs volume 1 and n_in == n_out");
    require((weight.shape.size() == 2 && uint64_t(weight.shape[0]) == cin && uint64_t(weight.shape[1]) == cout) ||
                (weight.shape.size() == 3 && weight.shape[0] == 1 && uint64_t(weight.shape[1]) == cin &&
                 uint64_t(weight.shape[2]) == cout),
            where, "weight " + weight.describe() + " must be [Cin, Cout] = [" + std::to_string(cin) + ", " +
                       std::to_string(cout) + "] for a 1x1 conv");
  } else {
    require(volume >= 1, where, "kernel map volume must be >= 1");
    require(weight.shape.size() == 3 && uint64_t(weight.shape[0]) == volume && uint64_t(weight.shape[1]) == cin &&
                uint64_t(weight.shape[2]) == cout,
            where, "weight " + weight.describe() + " must be [K^3, Cin, Cout] = [" + std::to_string(volume) + ", " +
                       std::to_string(cin) + ", " + std::to_string(cout) + "]");
    require((map.neighbors.dtype == DType::i32 || map.neighbors.dtype == DType::u32) &&
                uint64_t(map.neighbors.numel()) == n_out * volume,
            where, "neighbors " + map.neighbors.describe() + " must be i32 [n_out, volume] = [" + std::to_string(n_out) +
                       ", " + std::to_string(volume) + "]");
  }
  require(!epi.scale == !epi.shift, where, "scale and shift come together");
  for (const Tensor* t : {epi.scale, epi.shift}) {
    if (!t) continue;
    check_f32(*t, "scale/shift");
    require(uint64_t(t->numel()) == cout, where, "scale/shift " + t->describe() + " must have Cout elements");
  }
  if (epi.residual) {
    check_f32(*epi.residual, "residual");
    require(uint64_t(epi.residual->numel()) == n_out * cout, where,
            "residual " + epi.residual->describe() + " must be [n_out, Cout] like " + out_feats.describe());
    require(!ops::detail::overlaps(*epi.residual, out_feats), where, "residual must not overlap out_feats");
  }
  require(!ops::detail::overlaps(in_feats, out_feats) && !ops::detail::overlaps(weight, out_feats), where,
          "out_feats must not overlap the inputs");
  for (uint64_t n : {n_in * cin, n_out * cout, volume * cin * cout, n_out * volume})
    ops::detail::require_u32_elements(n, where, "an operand");
  if (n_out == 0) return;

  const bool vec_in = cin % 4 == 0 && in_feats.view.offset % 16 == 0;
  const bool vec_out = cout % 4 == 0 && weight.view.offset % 16 == 0 && out_feats.view.offset % 16 == 0 &&
                       (!epi.scale || epi.scale->view.offset % 16 == 0) &&
                       (!epi.shift || epi.shift->view.offset % 16 == 0) &&
                       (!epi.residual || epi.residual->view.offset % 16 == 0);
  const bool cpu = rec.context().caps().vk_type == VK_PHYSICAL_DEVICE_TYPE_CPU;
  // Bindings a variant does not read get the weight tensor (never fetched); an empty input has no present
  // pair, so it is never read either (a texel view must not be empty).
  const uint32_t ci = vec_in ? 4 : 1, co = vec_out ? 4 : 1;
  const Tensor& feats = n_in == 0 ? weight : in_feats;
  const Tensor& scale = epi.scale ? *epi.scale : weight;
  const Tensor& shift = epi.shift ? *epi.shift : weight;
  const Tensor& residual = epi.residual ? *epi.residual : weight;
  if (!map.identity && cin <= kRowsMaxCin) {
    // llvmpipe's per-invocation loop limit (see loop_iterations): the offset loop and its Cin loops.
    require_loop_budget(cpu, volume * (cin + 2) + 8, where,
                        "kernel volume " + std::to_string(volume) + " with Cin " + std::to_string(cin));
    const uint32_t rows = kRowsPerLane ? kRowsPerLane : cpu ? 8 : 2;
    const uint32_t col4 = uint32_t(std::min<uint64_t>(8, ops::detail::ceil_div(cout, 4)));
    const uint64_t col_blocks = ops::detail::ceil_div(cout, 4ull * col4);
    const auto grid = ops::detail::flat_grid(
        ops::detail::ceil_div(ops::detail::ceil_div(n_out, rows), kRowsWorkgroup), where);
    auto& rp = rec.context().pipeline(
        "sparse_conv_rows", {{0, kRowsWorkgroup}, {3, rows}, {4, col4}, {7, vec_out ? 1u : 0u},
                             {8, epi.scale ? 1u : 0u}, {9, epi.residual ? 1u : 0u}, {10, epi.relu ? 1u : 0u},
                             {11, uint32_t(cin)}});
    const RowsPush push{uint32_t(n_out), uint32_t(cout), uint32_t(volume)};
    rec.dispatch(rp,
                 {gpu::in(feats, 1), gpu::in(weight, co), gpu::in(map.neighbors), gpu::in(scale, co),
                  gpu::in(shift, co), gpu::in(residual, co), gpu::inout(out_feats)},
                 push, grid.x, uint32_t(col_blocks), grid.y, where);
    return;
  }
  const Block b = choose_block(cpu, n_out, cin, cout, volume);
  require_loop_budget(cpu, loop_iterations(volume, cin, b), where,
                      "kernel volume " + std::to_string(volume) + " with Cin " + std::to_string(cin));
  const uint64_t col_groups = ops::detail::ceil_div(cout, 4ull * b.col4 * b.lanes);
  if (map.parts > 0 && !kNoPlan) {
    require(map.part_volume >= 1 && uint64_t(map.parts) * map.part_volume >= volume && map.order.dtype == DType::u32 &&
                uint64_t(map.order.numel()) == uint64_t(map.parts) * n_out,
            where, "the kernel map's tile plan does not match the map (" + map.order.describe() + ")");
    // llvmpipe's per-invocation loop limit (see loop_iterations): the mask loop, then per offset its Cin loop.
    const uint64_t steps = (cin + 4 * b.unroll - 1) / (4 * b.unroll);
    require_loop_budget(cpu, 2 * map.part_volume + map.part_volume * (steps + 2) + 8, where,
                        "Cin " + std::to_string(cin) + " with parts of " + std::to_string(map.part_volume) + " offsets");
    // Tiles of kTile rows; a part's dispatch starts from the sums of the previous ones, so only the last one
    // applies the epilogue.
    const auto grid = ops::detail::flat_grid(ops::detail::ceil_div(n_out, kTile), where);
    for (uint32_t q = 0; q < map.parts; ++q) {
      const bool last = q + 1 == map.parts;
      auto& tp = rec.context().pipeline(
          "sparse_conv_tiles",
          {{0, b.lanes}, {3, kTile}, {4, b.col4}, {5, b.unroll}, {6, vec_in ? 1u : 0u}, {7, vec_out ? 1u : 0u},
           {8, last && epi.scale ? 1u : 0u}, {9, last && epi.residual ? 1u : 0u}, {10, last && epi.relu ? 1u : 0u},
           {11, q > 0 ? 1u : 0u}});
      const TilesPush push{uint32_t(n_out), uint32_t(cin), uint32_t(cout), uint32_t(volume), q, map.part_volume};
      rec.dispatch(tp,
                   {gpu::in(feats, ci), gpu::in(weight, co), gpu::in(map.neighbors), gpu::in(map.order),
                    gpu::in(scale, co), gpu::in(shift, co), gpu::in(residual, co), gpu::inout(out_feats)},
                   push, uint32_t(col_groups), grid.x, grid.y, last ? "sparse_conv" : "sparse_conv_part");
    }
    return;
  }
  const uint32_t row_groups = std::max(1u, kRowGroups);
  const uint64_t blocks = ops::detail::ceil_div(n_out, b.pool);

  // The present pairs of every (block of P rows, k), in row order: on CPU drivers each conv workgroup builds
  // its own block's lists (OWN_LISTS, one dispatch fewer) where every lane has columns, one workgroup owns each
  // block and the lanes' list loops fit the loop budget; else a pre-pass dispatch builds them all.
  const Tensor pairs = rec.scratch(DType::i32, {int64_t(blocks * volume * b.pool), 2});
  const Tensor counts = rec.scratch(DType::i32, {int64_t(blocks * volume)});
  const uint64_t list_loops = (volume + b.lanes - 1) / b.lanes * (b.pool + 2) + 2;
  const bool own_lists = cpu && !kNoOwnLists && !map.identity && row_groups == 1 && col_groups == 1 &&
                         cout % (4ull * b.col4 * b.lanes) == 0 &&
                         loop_iterations(volume, cin, b) + list_loops <= kLoopBudget;
  const bool subgroup_sync =
      own_lists && !kNoSubgroupSync && rec.context().caps().workgroup_is_one_subgroup(b.lanes * row_groups);
  if (!own_lists) {
    auto& pp = rec.context().pipeline("sparse_conv_pairs", {{0, kPairsWorkgroup}});
    const auto g = ops::detail::flat_grid(ops::detail::ceil_div(blocks * volume, kPairsWorkgroup), where);
    const PairsPush push{uint32_t(n_out), uint32_t(volume), uint32_t(blocks), map.identity ? 1u : 0u, b.pool};
    // An identity map has no table; the binding then gets the counts (never read).
    rec.dispatch(pp, {gpu::in(map.identity ? counts : map.neighbors), gpu::out(pairs), gpu::out(counts)}, push, g.x,
                 g.y, 1, "sparse_conv_pairs");
  }

  // The convolution over present pairs with the fused epilogue.
  auto& p = rec.context().pipeline(
      "sparse_conv", {{0, b.lanes}, {1, row_groups}, {3, b.slots}, {11, b.rest}, {4, b.col4}, {5, b.unroll},
                      {6, vec_in ? 1u : 0u}, {7, vec_out ? 1u : 0u}, {8, epi.scale ? 1u : 0u},
                      {9, epi.residual ? 1u : 0u}, {10, epi.relu ? 1u : 0u},
                      {12, (map.identity || map.one_pair_per_row) && !kNoSingle ? 1u : 0u},
                      {13, cpu && vec_out && !kNoOutTexel ? 1u : 0u}, {14, own_lists ? 1u : 0u},
                      {15, subgroup_sync ? 1u : 0u}});
  const auto grid = ops::detail::flat_grid(ops::detail::ceil_div(blocks, row_groups), where);
  const ConvPush push{uint32_t(n_out), uint32_t(cin), uint32_t(cout), uint32_t(volume), b.pool};
  // Without OWN_LISTS the list outputs and the table get the lists themselves (bound, never touched).
  const Tensor& table = own_lists ? map.neighbors : counts;
  rec.dispatch(p,
               {gpu::in(feats, ci), gpu::in(weight, co), gpu::in(pairs, 2), gpu::in(counts), gpu::in(scale, co),
                gpu::in(shift, co), gpu::in(residual, co), gpu::inout(out_feats), gpu::in(out_feats, co),
                gpu::out(pairs), gpu::out(counts), gpu::in(table)},
               push, uint32_t(col_groups), grid.x, grid.y, where);
}

FoldedBatchNorm fold_batchnorm(const std::vector<float>& gamma, const std::vector<float>& beta,
                               const std::vector<float>& running_mean, const std::vector<float>& running_var,
                               float eps) {
  const size_t c = gamma.size();
  require(beta.size() == c && running_mean.size() == c && running_var.size() == c, "fold_batchnorm",
          "gamma, beta, running_mean and running_var must have the same length");
  FoldedBatchNorm f;
  f.scale.resize(c);
  f.shift.resize(c);
  for (size_t i = 0; i < c; ++i) {
    const double s = double(gamma[i]) / std::sqrt(double(running_var[i]) + double(eps));
    f.scale[i] = float(s);
    f.shift[i] = float(double(beta[i]) - double(running_mean[i]) * s);
  }
  return f;
}

}  // namespace esam::sparse
