#pragma once
// The process's resident memory (host RSS), for the per-frame memory record of a run.
#include <cstdint>

namespace esam::session {

// Bytes of this process resident in RAM now (Linux /proc/self/statm; 0 where that is unavailable).
uint64_t resident_set_bytes();

}  // namespace esam::session
