#pragma once
/// @file
/// ESAM-VK's public API in one include: devices, recordings, the online session and its results.
/// Link with esam_vk::esam_vk (CMake: find_package(esam_vk CONFIG REQUIRED)) or `pkg-config esam_vk`.
#include "esam/device.h"
#include "esam/error.h"
#include "esam/recording.h"
#include "esam/session.h"
#include "esam/types.h"
#include "esam/version.h"
