cmake_minimum_required(VERSION 3.25)
project(esam_vk VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
option(ESAM_BUILD_TESTS "Build the test suite" ON)
option(ESAM_NATIVE_BASELINE "Compile the CPU (Eigen) benchmark baseline with -march=native" ON)

find_package(Vulkan REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
include(cmake/Shaders.cmake)
include(cmake/OpenCVModules.cmake)

# The library: runtime (src/gpu), kernels (src/ops) and the embedded SPIR-V of shaders/.
file(GLOB_RECURSE ESAM_CORE_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(esam_core STATIC ${ESAM_CORE_SOURCES})
target_include_directories(esam_core PUBLIC include PRIVATE src)
target_link_libraries(esam_core PUBLIC Vulkan::Vulkan PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(esam_core PRIVATE -Wall -Wextra -Wno-missing-field-initializers)
esam_add_shaders(esam_core "${PROJECT_SOURCE_DIR}/shaders")

# CPU baselines for the benchmark (Eigen with OpenMP threads); kept in their own library so that only
# they are built for the native ISA.
file(GLOB ESAM_BASELINE_SOURCES CONFIGURE_DEPENDS host/baseline/*.cpp)
add_library(esam_baseline STATIC ${ESAM_BASELINE_SOURCES})
target_include_directories(esam_baseline PUBLIC host)
target_link_libraries(esam_baseline PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
target_compile_options(esam_baseline PRIVATE -O3)
if(ESAM_NATIVE_BASELINE)
  target_compile_options(esam_baseline PRIVATE -march=native)
endif()

# Host-side I/O: RGB-D frames, trajectories (OpenCV imgcodecs for PNG/JPEG).
file(GLOB ESAM_IO_SOURCES CONFIGURE_DEPENDS host/io/*.cpp)
add_library(esam_io STATIC ${ESAM_IO_SOURCES})
target_include_directories(esam_io PUBLIC host)
target_link_libraries(esam_io PUBLIC esam_core esam_opencv)

# Evaluation: ScanNet instance AP as ESAM computes it, 1-NN mapping to mesh vertices (nanoflann k-d tree).
file(GLOB ESAM_EVAL_SOURCES CONFIGURE_DEPENDS host/eval/*.cpp)
add_library(esam_eval STATIC ${ESAM_EVAL_SOURCES})
target_include_directories(esam_eval PUBLIC host)
target_link_libraries(esam_eval PUBLIC esam_core)

# Online merging on the host: exact assignment (spec §7.4).
file(GLOB ESAM_MERGE_SOURCES CONFIGURE_DEPENDS host/merge/*.cpp)
add_library(esam_merge STATIC ${ESAM_MERGE_SOURCES})
target_include_directories(esam_merge PUBLIC host)
target_link_libraries(esam_merge PUBLIC esam_core)

# The command-line tool, built at build/esam.
file(GLOB ESAM_CLI_SOURCES CONFIGURE_DEPENDS host/cli/*.cpp)
add_executable(esam ${ESAM_CLI_SOURCES})
target_include_directories(esam PRIVATE host)
target_link_libraries(esam PRIVATE esam_core esam_io esam_baseline nlohmann_json::nlohmann_json CLI11::CLI11)
set_target_properties(esam PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}")

if(ESAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
