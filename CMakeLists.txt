cmake_minimum_required(VERSION 3.25)
project(esam_vk VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
option(ESAM_BUILD_TESTS "Build the test suite" ON)
option(ESAM_BUILD_PYTHON "Build the Python module esam_vk (pybind11, Debian's /usr/bin/python3)" ON)
# One shared library (libesam_vk) exports the public API; everything else is hidden and position-independent
# so that the internal static libraries can be linked into it.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
include(GNUInstallDirs)
option(ESAM_NATIVE_BASELINE "Compile the CPU (Eigen) benchmark baseline with -march=native" ON)
# libFuzzer targets for every parser of outside data (tests/fuzz/, `make fuzz`): clang only; every library
# is then built with AddressSanitizer, UndefinedBehaviorSanitizer and libFuzzer's coverage instrumentation.
option(ESAM_FUZZ "Build the libFuzzer targets of tests/fuzz (clang)" OFF)
if(ESAM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ESAM_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Vulkan REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
include(cmake/Shaders.cmake)
include(cmake/OpenCVModules.cmake)

# The library: runtime (src/gpu), kernels (src/ops), the sparse engine (src/sparse), the model (src/model), SAM
# (src/sam) and the embedded SPIR-V of shaders/.
file(GLOB_RECURSE ESAM_CORE_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(esam_core STATIC ${ESAM_CORE_SOURCES})
configure_file(include/esam/version.h.in ${PROJECT_BINARY_DIR}/include/esam/version.h @ONLY)
target_include_directories(esam_core PUBLIC include ${PROJECT_BINARY_DIR}/include PRIVATE src)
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

# Host libraries, one per folder of host/ (globbed; a folder without sources yet gives an empty
# INTERFACE library so that the targets below can always link to it). They may use the library's private
# headers (src/, e.g. model/npy.h), which are never installed.
function(esam_host_library name dir)
  file(GLOB srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/host/${dir}/*.cpp)
  if(srcs)
    add_library(${name} STATIC ${srcs})
    target_include_directories(${name} PUBLIC host PRIVATE src)
    target_link_libraries(${name} PUBLIC ${ARGN})
    target_compile_options(${name} PRIVATE -Wall -Wextra -Wno-missing-field-initializers)
  else()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE host)
    target_link_libraries(${name} INTERFACE ${ARGN})
  endif()
endfunction()

# RGB-D recordings and frames (OpenCV imgcodecs for PNG/JPEG).
esam_host_library(esam_io io esam_core esam_opencv nlohmann_json::nlohmann_json)
# Evaluation: ScanNet instance AP as ESAM computes it, 1-NN mapping to mesh vertices (nanoflann k-d tree).
esam_host_library(esam_eval eval esam_core esam_io esam_pipeline nlohmann_json::nlohmann_json)
# Online merging on the host: exact assignment, merger state (docs/inference.md §7).
esam_host_library(esam_merge merge esam_core)
# Procedural RGB-D scenes with ground truth and fake-SAM masks (`esam synth`).
esam_host_library(esam_synth synth esam_core esam_io esam_opencv nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
# Per-frame pipeline pieces: 2D mask sources, superpoints.
esam_host_library(esam_pipeline pipeline esam_core esam_io esam_opencv)
# SAM's host side: upsampling of low-res logits, the automatic mask generator's filters and NMS, prompts.
esam_host_library(esam_sam sam esam_core esam_pipeline esam_opencv)
# Result writers: PLY, JSON, render.
esam_host_library(esam_output output esam_core esam_io esam_merge esam_opencv nlohmann_json::nlohmann_json)
# The online session (`esam run`): frames → superpoints → model or geometric segmenter → merger → outputs.
esam_host_library(esam_session session esam_core esam_io esam_pipeline esam_sam esam_merge esam_output nlohmann_json::nlohmann_json)
set(ESAM_HOST_LIBS esam_io esam_eval esam_merge esam_synth esam_pipeline esam_sam esam_output esam_session)

# The public library (include/esam/{esam_vk,device,error,export,recording,session,types,version}.h), shared,
# versioned; host/api implements it over the internal libraries above, which it links privately.
file(GLOB ESAM_API_SOURCES CONFIGURE_DEPENDS host/api/*.cpp)
add_library(esam_vk SHARED ${ESAM_API_SOURCES})
add_library(esam_vk::esam_vk ALIAS esam_vk)
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(ESAM_SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})  # before 1.0 a minor release may break the ABI
else()
  set(ESAM_SOVERSION ${PROJECT_VERSION_MAJOR})
endif()
set_target_properties(esam_vk PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${ESAM_SOVERSION}
                      LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}")
target_include_directories(esam_vk PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                           $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                           PRIVATE host src)
target_link_libraries(esam_vk PRIVATE esam_core ${ESAM_HOST_LIBS})
target_compile_options(esam_vk PRIVATE -Wall -Wextra -Wno-missing-field-initializers)
target_link_options(esam_vk PRIVATE -Wl,--no-undefined)
set(ESAM_PUBLIC_HEADERS device.h error.h esam_vk.h export.h recording.h session.h types.h)
list(TRANSFORM ESAM_PUBLIC_HEADERS PREPEND ${PROJECT_SOURCE_DIR}/include/esam/)
list(APPEND ESAM_PUBLIC_HEADERS ${PROJECT_BINARY_DIR}/include/esam/version.h)

# The command-line tool, built at build/esam. Each host/cli/cmd_*.cpp registers its own sub-command.
file(GLOB ESAM_CLI_SOURCES CONFIGURE_DEPENDS host/cli/*.cpp)
add_executable(esam ${ESAM_CLI_SOURCES})
target_include_directories(esam PRIVATE host src)
target_link_libraries(esam PRIVATE esam_core ${ESAM_HOST_LIBS} esam_baseline nlohmann_json::nlohmann_json CLI11::CLI11)
set_target_properties(esam PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}")
# The benchmark finds the bundled data (../shared/data) and the PyTorch reference (tools/reference) here.
target_compile_definitions(esam PRIVATE ESAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(ESAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ESAM_BUILD_PYTHON)
  add_subdirectory(host/python)
endif()
if(ESAM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
include(cmake/Install.cmake)
