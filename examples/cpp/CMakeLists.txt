# A program outside ESAM-VK's build that uses the installed package:
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=<install prefix> && cmake --build build-example
cmake_minimum_required(VERSION 3.16)
project(esam_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(esam_vk 0.1 CONFIG REQUIRED)
add_executable(esam_example main.cpp)
target_link_libraries(esam_example PRIVATE esam_vk::esam_vk)
