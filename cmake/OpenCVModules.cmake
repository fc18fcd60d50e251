# Debian's per-module OpenCV packages (libopencv-core-dev, libopencv-imgcodecs-dev, ...) ship no CMake
# config (only the libopencv-dev meta package does), so the modules ESAM-VK uses are found directly.
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
add_library(esam_opencv INTERFACE)
target_include_directories(esam_opencv INTERFACE ${OPENCV_INCLUDE_DIR})
# ximgproc (graph segmentation of the built-in 2D segmenter) comes from libopencv-contrib-dev.
foreach(module core imgproc imgcodecs ximgproc)
  find_library(OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
  target_link_libraries(esam_opencv INTERFACE ${OPENCV_${module}_LIBRARY})
endforeach()
