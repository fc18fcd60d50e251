# The esam_vk Python module (pybind11), built against Debian's /usr/bin/python3 and linked to the shared
# library target esam_vk. From the build tree: PYTHONPATH=<build>/python /usr/bin/python3 -c "import esam_vk".
include(GNUInstallDirs)

set(ESAM_PYTHON /usr/bin/python3 CACHE FILEPATH "The Python interpreter the esam_vk module is built for (Debian's)")
# FindPython mode of pybind11, with the interpreter fixed (the python3 on PATH may be another one).
set(PYBIND11_FINDPYTHON ON)
set(Python_EXECUTABLE "${ESAM_PYTHON}")
find_package(pybind11 2.6 CONFIG REQUIRED)

pybind11_add_module(esam_vk_python
  ${CMAKE_CURRENT_SOURCE_DIR}/module.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/recording.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/session.cpp)
target_link_libraries(esam_vk_python PRIVATE esam_vk)
target_compile_options(esam_vk_python PRIVATE -Wall -Wextra)
set_target_properties(esam_vk_python PROPERTIES
  OUTPUT_NAME esam_vk
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/python")

# Installed: <prefix>/<ESAM_PYTHON_INSTALL_DIR>/esam_vk.*.so finds libesam_vk.so in <prefix>/<libdir>.
set(ESAM_PYTHON_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages"
    CACHE STRING "Where `cmake --install` puts the esam_vk Python module (relative to the prefix, or absolute)")
if(IS_ABSOLUTE "${ESAM_PYTHON_INSTALL_DIR}")
  set(_esam_py_dir "${ESAM_PYTHON_INSTALL_DIR}")
else()
  set(_esam_py_dir "${CMAKE_INSTALL_PREFIX}/${ESAM_PYTHON_INSTALL_DIR}")
endif()
file(RELATIVE_PATH _esam_py_to_lib "${_esam_py_dir}" "${CMAKE_INSTALL_FULL_LIBDIR}")
string(REGEX REPLACE "/$" "" _esam_py_to_lib "${_esam_py_to_lib}")
if(_esam_py_to_lib STREQUAL "")
  set(_esam_py_to_lib ".")
endif()
set_target_properties(esam_vk_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_esam_py_to_lib}")
install(TARGETS esam_vk_python LIBRARY DESTINATION "${ESAM_PYTHON_INSTALL_DIR}" COMPONENT python)

# tests/python (pytest) against the module in the build tree, with the `esam` tool making the data.
if(ESAM_BUILD_TESTS)
  enable_testing()
  add_test(NAME python_module
           COMMAND ${ESAM_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_SOURCE_DIR}/tests/python)
  # As tests/CMakeLists.txt: validation on, SAM off (ESAM_SAM_WEIGHTS=); VK_DRIVER_FILES comes from the
  # environment ctest runs in (e.g. VK_DRIVER_FILES=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json ctest).
  set_tests_properties(python_module PROPERTIES TIMEOUT 600 ENVIRONMENT
    "ESAM_VALIDATION=1;ESAM_SAM_WEIGHTS=;PYTHONPATH=${CMAKE_BINARY_DIR}/python;ESAM_TOOL=$<TARGET_FILE:esam>;ESAM_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
endif()
