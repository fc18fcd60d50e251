#pragma once
/// @file
/// ESAM_API marks what the shared library libesam_vk exports: the public API of the headers next to this
/// one. Everything else in the library is hidden (built with -fvisibility=hidden).
#if defined(_WIN32)
#define ESAM_API
#else
#define ESAM_API __attribute__((visibility("default")))
#endif
