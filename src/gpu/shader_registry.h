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
};

std::span<const ShaderModuleWords> shader_registry();

}  // namespace esam::gpu
