// Sparse convolution op: argument checks, register-block choice and the dispatch of one of three kernels:
// shaders/sparse_conv_rows.comp for few input channels (the 5³ input conv), shaders/sparse_conv_tiles.comp for
// maps with a tile plan (small up-sampling maps, see esam/sparse/sparse_tile_plan.h), else
// shaders/sparse_conv.comp (per-offset pair lists from shaders/sparse_conv_pairs.comp).
#include "esam/sparse/conv.h"

#include <algorithm>
#include <cmath>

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

constexpr uint32_t kPairsWorkgroup = 64;
// The row kernel takes convs of at most KernelTuning::spconv_rows_max_cin input channels (ESAM's only one is
// the 5³ input conv on RGB): R rows x 4·TN4 columns per invocation, lanes along rows. CPU drivers take R = 8;
// GPUs take 2, for more threads in flight (not tuned on GPUs).
constexpr uint32_t kRowsWorkgroup = 64;

struct Block {
  uint32_t pool, slots, rest, col4, lanes, unroll;
};

// Worst case (every pair present) of the kernel's loop iterations per invocation, which must stay within the
// device's loop budget (DeviceCaps::loop_budget).
uint64_t loop_iterations(uint64_t volume, uint64_t cin, const Block& b) {
  const uint64_t steps = (cin + 4 * b.unroll - 1) / (4 * b.unroll);
  // Per k: whole groups of S pairs, then at most ceil((S - 1) / R) groups of R, each a Cin loop.
  const uint64_t groups = b.pool / b.slots + (b.slots - 1 + b.rest - 1) / b.rest;
  return 2 * (b.pool + 1) + volume * (2 + (groups + 2) * (steps + 2));
}

// A kernel whose worst-case loop count would pass the device's loop budget is refused.
void require_loop_budget(const gpu::DeviceCaps& caps, uint64_t iterations, const char* where, const std::string& what) {
  require(caps.loops_within_budget(iterations), where, what + " exceeds the loop budget of the CPU driver");
}

// Register blocks are sized within the CPU drivers' loop budget on every device, so that one choice serves all.
uint64_t block_loop_budget(const gpu::DeviceCaps& caps) {
  return caps.loop_budget ? caps.loop_budget : gpu::DeviceCaps::kCpuDriverLoopBudget;
}

// Lanes span Cout and share rows; wider column blocks amortise each input fetch over more FMAs, the lane
// count follows from Cout so that few lanes idle. A large pool keeps the partly filled last slot group of
// each k rare; it shrinks for small layers (parallelism) and for the loop budget.
// CPU drivers want a few workgroups per core, GPUs thousands of invocations in flight.
Block choose_block(const gpu::DeviceCaps& caps, const gpu::KernelTuning& t, uint64_t n_out, uint64_t cin, uint64_t cout,
                   uint64_t volume) {
  const bool cpu = caps.vk_type == VK_PHYSICAL_DEVICE_TYPE_CPU;
  const uint64_t budget = block_loop_budget(caps);
  // Under 256 output rows CPU drivers take 2 workgroups, one per lavapipe thread, not 4: smaller pools would
  // leave each offset less than one slot group of pairs.
  const uint64_t cpu_groups = n_out < 256 ? 2 : 4;
  const uint64_t min_groups = t.spconv_min_groups ? t.spconv_min_groups : cpu ? cpu_groups : 2048;
  Block b;
  const uint32_t groups = uint32_t((cout + 3) / 4);
  // 16 columns per lane from Cout = 128 up, 12 for Cout = 96, else 8: wider blocks amortise each input fetch.
  b.col4 = t.spconv_col4                     ? t.spconv_col4
           : groups % 4 == 0 && groups >= 32 ? 4
           : groups % 3 == 0 && groups >= 24 ? 3
           : groups >= 8                     ? 2
                                             : 1;
  b.col4 = std::min(b.col4, groups);
  b.lanes = std::clamp<uint32_t>((groups + b.col4 - 1) / b.col4, 1, std::max(1u, t.spconv_lanes));
  b.slots = t.spconv_slots ? t.spconv_slots : 12;
  b.rest = std::min(b.slots, std::max(1u, t.spconv_rest));
  const uint32_t cin4 = uint32_t((cin + 3) / 4);
  // 16 input channels per Cin step where there are few columns per lane (col4 <= 2, Cout <= 64), 8 otherwise
  // (16 at col4 = 4 would need twice the weight registers).
  b.unroll = std::min<uint32_t>(t.spconv_unroll                ? t.spconv_unroll
                                : cin4 % 4 == 0 && b.col4 <= 2 ? 4
                                : cin4 % 2 == 0                ? 2
                                                               : 1,
                                cin4);
  const uint64_t col_groups = ops::detail::ceil_div(cout, 4ull * b.col4 * b.lanes);
  // Maps with few pairs per output row (the stride-2 K = 2 maps: one pair of 8 offsets per fine voxel) and
  // inputs with few channels (the 5³ input conv: one Cin step per slot group) want larger pools, so that each
  // k's list fills whole slot groups. So do layers of at least 1,024 rows: pools from 800 (halved to the
  // workgroup count and equalised below); smaller 3³ layers keep 128.
  b.pool = t.spconv_pool         ? t.spconv_pool
           : t.spconv_pool_start ? t.spconv_pool_start
           : cin < 16            ? 256
           : n_out >= 1024       ? 800
           : volume == 8         ? 256
                                 : 128;
  while (!t.spconv_pool && b.pool > b.slots && ops::detail::ceil_div(n_out, b.pool) * col_groups < min_groups)
    b.pool /= 2;
  while (b.pool > b.slots && loop_iterations(volume, cin, b) > budget) b.pool /= 2;
  while (b.unroll < 8 && loop_iterations(volume, cin, b) > budget) b.unroll *= 2;
  // The slot count is a specialisation constant, so it depends on the layer's shape only, never on its row
  // count: a frame whose layers are smaller than any before must not build (and on CPU drivers JIT) a new
  // pipeline mid-stream. Short lists are covered by the groups of R after the whole groups of S, and the
  // sums are the same for any S (each pair's products are added to its output row in list order).
  // Equal pools. CPU drivers hand workgroups to their threads one at a time, so a dispatch of a few workgroups
  // ends with its slowest thread: 392 rows in pools of 128 are 3 full workgroups and one of 8, i.e. two rounds
  // on 2 threads for 1.5 rounds of work. Few workgroups are therefore rounded up to a multiple of 4 (1, 2 and 4
  // threads divide it; of 2 for the smallest layers, above) and the rows spread evenly over them; the pool only
  // shrinks, so the loop budget holds.
  if (!t.spconv_pool && n_out > 0) {
    uint64_t blocks = ops::detail::ceil_div(n_out, b.pool);
    if (cpu && blocks * col_groups < 32)
      blocks = std::min<uint64_t>(n_out, (blocks + cpu_groups - 1) / cpu_groups * cpu_groups);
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
          "kernel map (n_in " + std::to_string(map.n_in) + ", n_out " + std::to_string(map.n_out) +
              ") does not match " + in_feats.describe() + " -> " + out_feats.describe());
  const uint64_t volume = map.volume;
  if (map.identity) {
    require(volume == 1 && n_in == n_out, where, "an identity map needs volume 1 and n_in == n_out");
    require((weight.shape.size() == 2 && uint64_t(weight.shape[0]) == cin && uint64_t(weight.shape[1]) == cout) ||
                (weight.shape.size() == 3 && weight.shape[0] == 1 && uint64_t(weight.shape[1]) == cin &&
                 uint64_t(weight.shape[2]) == cout),
            where,
            "weight " + weight.describe() + " must be [Cin, Cout] = [" + std::to_string(cin) + ", " +
                std::to_string(cout) + "] for a 1x1 conv");
  } else {
    require(volume >= 1, where, "kernel map volume must be >= 1");
    require(weight.shape.size() == 3 && uint64_t(weight.shape[0]) == volume && uint64_t(weight.shape[1]) == cin &&
                uint64_t(weight.shape[2]) == cout,
            where,
            "weight " + weight.describe() + " must be [K^3, Cin, Cout] = [" + std::to_string(volume) + ", " +
                std::to_string(cin) + ", " + std::to_string(cout) + "]");
    require((map.neighbors.dtype == DType::i32 || map.neighbors.dtype == DType::u32) &&
                uint64_t(map.neighbors.numel()) == n_out * volume,
            where,
            "neighbors " + map.neighbors.describe() + " must be i32 [n_out, volume] = [" + std::to_string(n_out) +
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
  const gpu::DeviceCaps& caps = rec.context().caps();
  const gpu::KernelTuning& t = rec.context().options().tuning;
  const bool cpu = caps.vk_type == VK_PHYSICAL_DEVICE_TYPE_CPU;
  // Bindings a variant does not read get the weight tensor (never fetched); an empty input has no present
  // pair, so it is never read either (a texel view must not be empty).
  const uint32_t ci = vec_in ? 4 : 1, co = vec_out ? 4 : 1;
  const Tensor& feats = n_in == 0 ? weight : in_feats;
  const Tensor& scale = epi.scale ? *epi.scale : weight;
  const Tensor& shift = epi.shift ? *epi.shift : weight;
  const Tensor& residual = epi.residual ? *epi.residual : weight;
  if (!map.identity && cin <= t.spconv_rows_max_cin) {
    // The loop budget (see loop_iterations): the offset loop and its Cin loops.
    require_loop_budget(caps, volume * (cin + 2) + 8, where,
                        "kernel volume " + std::to_string(volume) + " with Cin " + std::to_string(cin));
    const uint32_t rows = t.spconv_rows_r ? t.spconv_rows_r : cpu ? 8 : 2;
    const uint32_t col4 = uint32_t(std::min<uint64_t>(8, ops::detail::ceil_div(cout, 4)));
    const uint64_t col_blocks = ops::detail::ceil_div(cout, 4ull * col4);
    const auto grid =
        ops::detail::flat_grid(ops::detail::ceil_div(ops::detail::ceil_div(n_out, rows), kRowsWorkgroup), where);
    auto& rp = rec.context().pipeline("sparse_conv_rows", {{"local_size_x", kRowsWorkgroup},
                                                           {"R", rows},
                                                           {"TN4", col4},
                                                           {"VEC_OUT", vec_out ? 1u : 0u},
                                                           {"AFFINE", epi.scale ? 1u : 0u},
                                                           {"RESIDUAL", epi.residual ? 1u : 0u},
                                                           {"RELU", epi.relu ? 1u : 0u},
                                                           {"CIN", uint32_t(cin)}});
    const RowsPush push{uint32_t(n_out), uint32_t(cout), uint32_t(volume)};
    rec.dispatch(rp,
                 {gpu::in(feats, 1), gpu::in(weight, co), gpu::in(map.neighbors), gpu::in(scale, co),
                  gpu::in(shift, co), gpu::in(residual, co), gpu::inout(out_feats)},
                 push, grid.x, uint32_t(col_blocks), grid.y, where);
    return;
  }
  const Block b = choose_block(caps, t, n_out, cin, cout, volume);
  require_loop_budget(caps, loop_iterations(volume, cin, b), where,
                      "kernel volume " + std::to_string(volume) + " with Cin " + std::to_string(cin));
  const uint64_t col_groups = ops::detail::ceil_div(cout, 4ull * b.col4 * b.lanes);
  if (map.parts > 0 && !t.spconv_no_plan) {
    require(map.part_volume >= 1 && uint64_t(map.parts) * map.part_volume >= volume && map.order.dtype == DType::u32 &&
                uint64_t(map.order.numel()) == uint64_t(map.parts) * n_out,
            where, "the kernel map's tile plan does not match the map (" + map.order.describe() + ")");
    // The loop budget (see loop_iterations): the mask loop, then per offset its Cin loop.
    const uint64_t steps = (cin + 4 * b.unroll - 1) / (4 * b.unroll);
    require_loop_budget(
        caps, 2 * map.part_volume + map.part_volume * (steps + 2) + 8, where,
        "Cin " + std::to_string(cin) + " with parts of " + std::to_string(map.part_volume) + " offsets");
    // Tiles of `tile` rows; a part's dispatch starts from the sums of the previous ones, so only the last one
    // applies the epilogue.
    const uint32_t tile = std::max(1u, t.spconv_tile);
    const auto grid = ops::detail::flat_grid(ops::detail::ceil_div(n_out, tile), where);
    for (uint32_t q = 0; q < map.parts; ++q) {
      const bool last = q + 1 == map.parts;
      auto& tp = rec.context().pipeline("sparse_conv_tiles", {{"local_size_x", b.lanes},
                                                              {"T", tile},
                                                              {"TN4", b.col4},
                                                              {"U", b.unroll},
                                                              {"VEC_IN", vec_in ? 1u : 0u},
                                                              {"VEC_OUT", vec_out ? 1u : 0u},
                                                              {"AFFINE", last && epi.scale ? 1u : 0u},
                                                              {"RESIDUAL", last && epi.residual ? 1u : 0u},
                                                              {"RELU", last && epi.relu ? 1u : 0u},
                                                              {"ACCUMULATE", q > 0 ? 1u : 0u}});
      const TilesPush push{uint32_t(n_out), uint32_t(cin), uint32_t(cout), uint32_t(volume), q, map.part_volume};
      rec.dispatch(tp,
                   {gpu::in(feats, ci), gpu::in(weight, co), gpu::in(map.neighbors), gpu::in(map.order),
                    gpu::in(scale, co), gpu::in(shift, co), gpu::in(residual, co), gpu::inout(out_feats)},
                   push, uint32_t(col_groups), grid.x, grid.y, last ? "sparse_conv" : "sparse_conv_part");
    }
    return;
  }
  const uint32_t row_groups = std::max(1u, t.spconv_wg_rows);
  const uint64_t blocks = ops::detail::ceil_div(n_out, b.pool);

  // The present pairs of every (block of P rows, k), in row order: on CPU drivers each conv workgroup builds
  // its own block's lists (OWN_LISTS, one dispatch fewer) where every lane has columns, one workgroup owns each
  // block and the lanes' list loops fit the loop budget; else a pre-pass dispatch builds them all.
  const Tensor pairs = rec.scratch(DType::i32, {int64_t(blocks * volume * b.pool), 2});
  const Tensor counts = rec.scratch(DType::i32, {int64_t(blocks * volume)});
  const uint64_t list_loops = (volume + b.lanes - 1) / b.lanes * (b.pool + 2) + 2;
  const bool own_lists = cpu && !t.spconv_no_own_lists && !map.identity && row_groups == 1 && col_groups == 1 &&
                         cout % (4ull * b.col4 * b.lanes) == 0 &&
                         caps.loops_within_budget(loop_iterations(volume, cin, b) + list_loops);
  const bool subgroup_sync =
      own_lists && !t.spconv_no_subgroup_sync && caps.workgroup_is_one_subgroup(b.lanes * row_groups);
  if (!own_lists) {
    auto& pp = rec.context().pipeline("sparse_conv_pairs", {{"local_size_x", kPairsWorkgroup}});
    const auto g = ops::detail::flat_grid(ops::detail::ceil_div(blocks * volume, kPairsWorkgroup), where);
    const PairsPush push{uint32_t(n_out), uint32_t(volume), uint32_t(blocks), map.identity ? 1u : 0u, b.pool};
    // An identity map has no table; the binding then gets the counts (never read).
    rec.dispatch(pp, {gpu::in(map.identity ? counts : map.neighbors), gpu::out(pairs), gpu::out(counts)}, push, g.x,
                 g.y, 1, "sparse_conv_pairs");
  }

  // The convolution over present pairs with the fused epilogue.
  auto& p = rec.context().pipeline("sparse_conv",
                                   {{"local_size_x", b.lanes},
                                    {"local_size_y", row_groups},
                                    {"S", b.slots},
                                    {"R", b.rest},
                                    {"TN4", b.col4},
                                    {"U", b.unroll},
                                    {"VEC_IN", vec_in ? 1u : 0u},
                                    {"VEC_OUT", vec_out ? 1u : 0u},
                                    {"AFFINE", epi.scale ? 1u : 0u},
                                    {"RESIDUAL", epi.residual ? 1u : 0u},
                                    {"RELU", epi.relu ? 1u : 0u},
                                    {"SINGLE", (map.identity || map.one_pair_per_row) && !t.spconv_no_single ? 1u : 0u},
                                    {"OUT_TEXEL", cpu && vec_out && !t.spconv_no_out_texel ? 1u : 0u},
                                    {"OWN_LISTS", own_lists ? 1u : 0u},
                                    {"SUBGROUP_SYNC", subgroup_sync ? 1u : 0u}});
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
