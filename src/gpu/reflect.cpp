// Minimal SPIR-V reflection: the descriptor bindings of set 0, the push-constant block size and the
// specialization constants (ids and names) — enough to build the pipeline layout and to check every dispatch.
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <map>

#include "esam/error.h"
#include "esam/gpu/pipeline.h"

namespace esam::gpu {

namespace {
enum : uint32_t {
  OpName = 5,
  OpTypeInt = 21,
  OpTypeFloat = 22,
  OpTypeVector = 23,
  OpTypeMatrix = 24,
  OpTypeImage = 25,
  OpTypeSampledImage = 27,
  OpTypeArray = 28,
  OpTypeRuntimeArray = 29,
  OpTypeStruct = 30,
  OpTypePointer = 32,
  OpConstant = 43,
  OpSpecConstantComposite = 51,
  OpVariable = 59,
  OpDecorate = 71,
  OpMemberDecorate = 72
};
enum : uint32_t {
  DecSpecId = 1,
  DecBlock = 2,
  DecBufferBlock = 3,
  DecBuiltIn = 11,
  DecNonWritable = 24,
  DecBinding = 33,
  DecSet = 34,
  DecOffset = 35
};
constexpr uint32_t kBuiltInWorkgroupSize = 25;
enum : uint32_t { ScUniformConstant = 0, ScUniform = 2, ScPushConstant = 9, ScStorageBuffer = 12 };
constexpr uint32_t kDimBuffer = 5;

struct TypeInfo {
  uint32_t op = 0;
  std::vector<uint32_t> w;  // operands after the result id
};
}  // namespace

ShaderReflection reflect_spirv(const uint32_t* words, size_t count, const std::string& shader, const char* spec_names) {
  const std::string where = "SPIR-V of shader '" + shader + "'";
  require(count >= 5 && words[0] == 0x07230203u, where.c_str(), "not a SPIR-V module");
  std::map<uint32_t, TypeInfo> types;
  std::map<uint32_t, uint32_t> constants, binding, set, spec_id;
  std::map<uint32_t, std::string> names;
  std::map<uint32_t, bool> block, buffer_block, nonwritable;
  std::map<uint32_t, std::map<uint32_t, uint32_t>> member_offset;
  std::map<uint32_t, std::vector<uint32_t>> composites;  // spec constant composites: id -> constituents
  uint32_t workgroup_size = 0;                           // the id decorated BuiltIn WorkgroupSize
  struct Var {
    uint32_t type, id, sc;
  };
  std::vector<Var> vars;

  for (size_t i = 5; i < count;) {
    uint32_t op = words[i] & 0xFFFFu, n = words[i] >> 16;
    require(n > 0 && i + n <= count, where.c_str(), "truncated instruction");
    const uint32_t* a = words + i + 1;
    switch (op) {
      case OpName:
        names[a[0]] = reinterpret_cast<const char*>(a + 1);
        break;
      case OpTypeInt:
      case OpTypeFloat:
      case OpTypeVector:
      case OpTypeMatrix:
      case OpTypeImage:
      case OpTypeSampledImage:
      case OpTypeArray:
      case OpTypeRuntimeArray:
      case OpTypeStruct:
      case OpTypePointer:
        types[a[0]] = TypeInfo{op, std::vector<uint32_t>(a + 1, a + n - 1)};
        break;
      case OpConstant:
        if (n >= 4) constants[a[1]] = a[2];
        break;
      case OpSpecConstantComposite:
        composites[a[1]] = std::vector<uint32_t>(a + 2, a + n - 1);
        break;
      case OpVariable:
        vars.push_back({a[0], a[1], a[2]});
        break;
      case OpDecorate:
        if (a[1] == DecBinding)
          binding[a[0]] = a[2];
        else if (a[1] == DecSet)
          set[a[0]] = a[2];
        else if (a[1] == DecSpecId)
          spec_id[a[0]] = a[2];
        else if (a[1] == DecBlock)
          block[a[0]] = true;
        else if (a[1] == DecBufferBlock)
          buffer_block[a[0]] = true;
        else if (a[1] == DecNonWritable)
          nonwritable[a[0]] = true;
        else if (a[1] == DecBuiltIn && a[2] == kBuiltInWorkgroupSize)
          workgroup_size = a[0];
        break;
      case OpMemberDecorate:
        if (a[2] == DecOffset)
          member_offset[a[0]][a[1]] = a[3];
        else if (a[2] == DecNonWritable)
          nonwritable[a[0]] = true;
        break;
      default:
        break;
    }
    i += n;
  }

  // Byte size of a push-constant member type (scalars, vectors, matrices and fixed arrays).
  std::function<uint32_t(uint32_t)> size_of = [&](uint32_t id) -> uint32_t {
    auto it = types.find(id);
    require(it != types.end(), where.c_str(), "unknown type in push constants");
    const TypeInfo& t = it->second;
    switch (t.op) {
      case OpTypeInt:
      case OpTypeFloat:
        return t.w[0] / 8;
      case OpTypeVector:
      case OpTypeMatrix:
        return t.w[1] * size_of(t.w[0]);
      case OpTypeArray:
        return constants[t.w[1]] * size_of(t.w[0]);
      case OpTypeStruct: {
        uint32_t s = 0;
        for (uint32_t m = 0; m < t.w.size(); ++m) s = std::max(s, member_offset[id][m] + size_of(t.w[m]));
        return s;
      }
      default:
        fail(where, "unsupported type in push constants");
    }
  };

  ShaderReflection r;
  for (const Var& v : vars) {
    if (v.sc != ScUniformConstant && v.sc != ScUniform && v.sc != ScStorageBuffer && v.sc != ScPushConstant) continue;
    const TypeInfo& ptr = types.at(v.type);
    uint32_t pointee = ptr.w[1];
    if (v.sc == ScPushConstant) {
      r.push_bytes = size_of(pointee);
      continue;
    }
    require(set.count(v.id) && set[v.id] == 0, where.c_str(), "every resource must be in descriptor set 0");
    ResourceInfo res;
    res.binding = binding[v.id];
    res.name = names.count(v.id) ? names[v.id] : "";
    const TypeInfo& pt = types.at(pointee);
    if (v.sc == ScStorageBuffer || (v.sc == ScUniform && buffer_block[pointee])) {
      res.kind = ResourceKind::storage_buffer;
      res.readonly = nonwritable[pointee] || nonwritable[v.id];
    } else if (v.sc == ScUniform) {
      fail(where,
           "uniform buffers are not part of the pipeline convention (binding " + std::to_string(res.binding) + ")");
    } else {
      uint32_t image = pointee;
      bool sampled = pt.op == OpTypeSampledImage;
      if (sampled) image = pt.w[0];
      const TypeInfo& it = types.at(image);
      require(it.op == OpTypeImage && it.w[1] == kDimBuffer, where.c_str(),
              "binding " + std::to_string(res.binding) + " is an image or sampler; only texel buffers are supported");
      res.kind = sampled || it.w[5] == 1 ? ResourceKind::uniform_texel_buffer : ResourceKind::storage_texel_buffer;
      const TypeInfo& st = types.at(it.w[0]);
      res.sampled = st.op == OpTypeFloat ? SampledType::f32 : (st.w[1] ? SampledType::i32 : SampledType::u32);
    }
    r.resources.push_back(res);
  }
  std::sort(r.resources.begin(), r.resources.end(), [](auto& x, auto& y) { return x.binding < y.binding; });
  for (size_t i = 0; i < r.resources.size(); ++i)
    require(r.resources[i].binding == i, where.c_str(), "bindings must be 0..n-1 without gaps");
  for (auto& [id, sid] : spec_id) r.spec_ids.push_back(sid);
  std::sort(r.spec_ids.begin(), r.spec_ids.end());

  // Names: the workgroup size's components (local_size_x_id = N in GLSL), OpName, then the given table.
  if (composites.count(workgroup_size)) {
    const std::vector<uint32_t>& parts = composites[workgroup_size];
    for (size_t i = 0; i < parts.size() && i < 3; ++i)
      if (spec_id.count(parts[i])) r.spec_constants[std::string("local_size_") + char('x' + i)] = spec_id[parts[i]];
  }
  for (auto& [id, sid] : spec_id)
    if (names.count(id) && !names[id].empty()) r.spec_constants.emplace(names[id], sid);
  for (const char* p = spec_names; p && *p;) {
    const char* eq = std::strchr(p, '=');
    const char* end = std::strchr(p, ';');
    require(eq && end && eq < end, where.c_str(), "malformed specialization constant table");
    const uint32_t sid = uint32_t(std::strtoul(eq + 1, nullptr, 10));
    if (std::binary_search(r.spec_ids.begin(), r.spec_ids.end(), sid))
      r.spec_constants.emplace(std::string(p, eq), sid);
    p = end + 1;
  }
  return r;
}

}  // namespace esam::gpu
