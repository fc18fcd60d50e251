// ContextOptions::from_env: the library's ESAM_* environment variables (docs/tuning.md), read in one place
// when a context is configured.
#include <cstdlib>
#include <string>

#include "esam/gpu/context.h"

namespace esam::gpu {

namespace {
const char* env(const char* name) { return std::getenv(name); }

// Flags: set and not "0", "false" or "off".
bool flag(const char* v) {
  const std::string s = v;
  return !s.empty() && s != "0" && s != "false" && s != "off";
}

// Kernel knobs are numbers (flags: non-zero numbers).
void set_u32(const char* name, uint32_t& field) {
  if (const char* v = env(name)) field = uint32_t(std::strtoul(v, nullptr, 10));
}
void set_bool(const char* name, bool& field) {
  if (const char* v = env(name)) field = std::strtoul(v, nullptr, 10) != 0;
}

KernelTuning tuning_from_env(KernelTuning t) {
  set_u32("ESAM_GEMM_LANES", t.gemm_lanes);
  set_u32("ESAM_GEMM_ROWS", t.gemm_rows);
  set_u32("ESAM_GEMM_COL4", t.gemm_col4);
  set_u32("ESAM_SPCONV_POOL", t.spconv_pool);
  set_u32("ESAM_SPCONV_POOL_START", t.spconv_pool_start);
  if (const char* v = env("ESAM_SPCONV_SLOTS")) {  // a given slot count is kept as is (at least 1)
    const uint32_t n = uint32_t(std::strtoul(v, nullptr, 10));
    t.spconv_slots = n ? n : 1;
  }
  set_u32("ESAM_SPCONV_COL4", t.spconv_col4);
  set_u32("ESAM_SPCONV_LANES", t.spconv_lanes);
  set_u32("ESAM_SPCONV_UNROLL", t.spconv_unroll);
  set_u32("ESAM_SPCONV_WG_ROWS", t.spconv_wg_rows);
  set_u32("ESAM_SPCONV_MIN_GROUPS", t.spconv_min_groups);
  set_u32("ESAM_SPCONV_REST", t.spconv_rest);
  set_u32("ESAM_SPCONV_TILE", t.spconv_tile);
  set_u32("ESAM_SPCONV_ROWS_MAX_CIN", t.spconv_rows_max_cin);
  set_u32("ESAM_SPCONV_ROWS_R", t.spconv_rows_r);
  set_bool("ESAM_SPCONV_NO_PLAN", t.spconv_no_plan);
  set_bool("ESAM_SPCONV_NO_SINGLE", t.spconv_no_single);
  set_bool("ESAM_SPCONV_NO_OUT_TEXEL", t.spconv_no_out_texel);
  set_bool("ESAM_SPCONV_NO_OWN_LISTS", t.spconv_no_own_lists);
  set_bool("ESAM_SPCONV_NO_SUBGROUP_SYNC", t.spconv_no_subgroup_sync);
  set_u32("ESAM_ATTENTION_QB", t.attention_query_block);
  return t;
}
}  // namespace

ContextOptions ContextOptions::from_env(const ContextOptions& defaults) {
  ContextOptions o = defaults;
  if (const char* v = env("ESAM_DEVICE")) o.device = v;
  if (const char* v = env("ESAM_VALIDATION")) o.validation = flag(v);
  if (const char* v = env("ESAM_PROFILE_TRACE")) o.profile_trace = v;
  if (const char* v = env("ESAM_PROFILE")) o.profile = flag(v);
  o.profile = o.profile || !o.profile_trace.empty();
  if (const char* v = env("ESAM_NO_PUSH_DESCRIPTORS")) o.allow_push_descriptors = !flag(v);
  if (const char* v = env("ESAM_PIN_CPU_THREADS")) o.pin_cpu_driver_threads = std::string(v) != "0";
  o.tuning = tuning_from_env(o.tuning);
  return o;
}

ContextOptions ContextOptions::from_env() { return from_env(ContextOptions{}); }

}  // namespace esam::gpu
