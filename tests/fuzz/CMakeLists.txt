# libFuzzer targets (configure with -DESAM_FUZZ=ON and clang; tools/fuzz.sh runs them). Each links the
# library that holds its parser; seed corpora are in tests/fuzz/corpus/<target>/.
function(esam_fuzz_target name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/host)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/fuzz")
endfunction()

esam_fuzz_target(safetensors esam_core)
esam_fuzz_target(npy esam_core)
esam_fuzz_target(recording_lists esam_io esam_opencv)
esam_fuzz_target(processed_frame esam_io)
esam_fuzz_target(run_directory esam_eval)
esam_fuzz_target(image_header esam_io esam_opencv)
