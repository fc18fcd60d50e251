find_package(GTest REQUIRED)

# Kernel and runtime tests: every op against a CPU reference (tests/ref), under the validation layer.
file(GLOB ESAM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/ref/*.cpp)
add_executable(esam_tests ${ESAM_TEST_SOURCES})
target_include_directories(esam_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(esam_tests PRIVATE esam_core ${ESAM_HOST_LIBS} esam_vk GTest::gtest nlohmann_json::nlohmann_json)
set_target_properties(esam_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}")
# Fixtures (tests/fixtures) are read from the source tree.
target_compile_definitions(esam_tests PRIVATE ESAM_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# ESAM_SAM_WEIGHTS= (empty): --masks auto behaves as on a machine without SAM installed, as in CI.
set(ESAM_TEST_ENV "ESAM_VALIDATION=1;ESAM_SAM_WEIGHTS=")
# Default lavapipe subgroup size (8), and 4 / 16 to catch subgroup-size assumptions in the kernels.
add_test(NAME kernels COMMAND esam_tests)
add_test(NAME kernels_subgroup4 COMMAND esam_tests --gtest_filter=Kernel*)
add_test(NAME kernels_subgroup16 COMMAND esam_tests --gtest_filter=Kernel*)
add_test(NAME kernels_no_push_descriptors COMMAND esam_tests --gtest_filter=Kernel*:Runtime*)
set_tests_properties(kernels PROPERTIES ENVIRONMENT "${ESAM_TEST_ENV}")
set_tests_properties(kernels_subgroup4 PROPERTIES ENVIRONMENT "${ESAM_TEST_ENV};LP_NATIVE_VECTOR_WIDTH=128")
set_tests_properties(kernels_subgroup16 PROPERTIES ENVIRONMENT "${ESAM_TEST_ENV};LP_NATIVE_VECTOR_WIDTH=512")
set_tests_properties(kernels_no_push_descriptors PROPERTIES ENVIRONMENT "${ESAM_TEST_ENV};ESAM_NO_PUSH_DESCRIPTORS=1")
# The sparse conv as GPUs run it: pair lists from the pre-pass dispatch and partial sums read back through the
# SSBO (CPU drivers build the lists in the conv and read a texel view).
add_test(NAME sparse_conv_gpu_paths COMMAND esam_tests --gtest_filter=KernelSparseConv.*)
set_tests_properties(sparse_conv_gpu_paths PROPERTIES ENVIRONMENT
                     "${ESAM_TEST_ENV};ESAM_SPCONV_NO_OUT_TEXEL=1;ESAM_SPCONV_NO_OWN_LISTS=1")

# The CLI: `esam info` and a short benchmark must run and print valid output.
add_test(NAME cli_info COMMAND esam info --json)
add_test(NAME cli_bench_smoke COMMAND esam bench all --quick)
set_tests_properties(cli_info cli_bench_smoke PROPERTIES ENVIRONMENT "${ESAM_TEST_ENV}")
# ESAM_PROFILE=1 prints the per-label table at exit.
add_test(NAME cli_profile COMMAND esam bench dispatch --quick)
set_tests_properties(cli_profile PROPERTIES ENVIRONMENT "${ESAM_TEST_ENV};ESAM_PROFILE=1"
                     PASS_REGULAR_EXPRESSION "esam profile \\(GPU time per dispatch label\\).*noop")
# `esam eval` with a --gt folder that holds no ground truth must stop with a clear error naming it.
add_test(NAME cli_eval_bad_input COMMAND esam eval --pred ${CMAKE_CURRENT_BINARY_DIR}/no_such_run --gt ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli_eval_bad_input PROPERTIES PASS_REGULAR_EXPRESSION "esam: error: .*tests: no ground truth found")
# `esam synth` writes a small scene (the library itself is covered by the Synth* suites).
add_test(NAME cli_synth_smoke COMMAND esam synth --out ${CMAKE_CURRENT_BINARY_DIR}/synth_smoke --seed 1 --preset small --frames 2 --force)

# `esam run`: bad inputs (tiny recordings written by the test) and a short real run. The shared real data
# sit at ../shared/data beside the checkout (../../shared/data from a worktree under wt/).
set(ESAM_SHARED_DATA "")
foreach(candidate "${PROJECT_SOURCE_DIR}/../shared/data" "${PROJECT_SOURCE_DIR}/../../shared/data")
  if(NOT ESAM_SHARED_DATA AND EXISTS "${candidate}/livingroom1-micro")
    get_filename_component(ESAM_SHARED_DATA "${candidate}" ABSOLUTE)
  endif()
endforeach()
add_test(NAME cli_run COMMAND esam_tests --gtest_filter=CliRun*)
set_tests_properties(cli_run PROPERTIES ENVIRONMENT "${ESAM_TEST_ENV};ESAM_SHARED_DATA=${ESAM_SHARED_DATA}")
if(ESAM_SHARED_DATA)
  add_test(NAME cli_run_livingroom COMMAND esam run "${ESAM_SHARED_DATA}/livingroom1-micro" --out
           "${CMAKE_BINARY_DIR}/cli_run_livingroom" --max-frames 2)
  set_tests_properties(cli_run_livingroom PROPERTIES ENVIRONMENT "${ESAM_TEST_ENV}"
                       PASS_REGULAR_EXPRESSION "2 of 2 frames merged.*render.png")
endif()

# The PyTorch reference and the weight tools (Debian's python3-torch under /usr/bin/python3).
add_test(NAME python_tools COMMAND /usr/bin/python3 -W ignore::UserWarning -m unittest discover -s tests -t .
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/tools/reference)
set_tests_properties(python_tools PROPERTIES TIMEOUT 120)
add_test(NAME python_train COMMAND /usr/bin/python3 -W ignore::UserWarning -m unittest discover -s tests -t .
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/tools/train)
set_tests_properties(python_train PROPERTIES TIMEOUT 180)
# The shipped model (models/) through ESAM-VK and the float64 PyTorch reference on fresh synth frames.
if(EXISTS ${PROJECT_SOURCE_DIR}/models/esam-small.safetensors)
  add_test(NAME shipped_model_parity COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/train/check_shipped_model.py
           --esam $<TARGET_FILE:esam> --weights ${PROJECT_SOURCE_DIR}/models/esam-small.safetensors
           --work ${CMAKE_CURRENT_BINARY_DIR}/shipped_model_parity)
  set_tests_properties(shipped_model_parity PROPERTIES ENVIRONMENT "${ESAM_TEST_ENV}" TIMEOUT 300)
endif()

# The installed package as an outside program uses it: cmake --install to a temporary prefix, the example
# consumer (examples/cpp) found through find_package and run, pkg-config, the installed Python module.
add_test(NAME package_consumer COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package_consumer_test.sh ${CMAKE_BINARY_DIR}
         ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/package_consumer)
set_tests_properties(package_consumer PROPERTIES ENVIRONMENT "${ESAM_TEST_ENV}" TIMEOUT 600)
