#pragma once
// The SPIR-V of every shader in shaders/, embedded at build time (see cmake/Shaders.cmake).
#include <cstddef>
#include <cstdint>
#include <span>

namespace esam::gpu {

struct ShaderModuleWords {
  const char* name;
  const uint32_t* words;
  size_t count;
  const char* spec_names;  // "NAME=constant_id;..." from the unoptimised module (the embedded one has no names)
};

std::span<const ShaderModuleWords> shader_registry();

}  // namespace esam::gpu
