#include "session/process_memory.h"

#include <cstdio>

#include <unistd.h>

namespace esam::session {

uint64_t resident_set_bytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  unsigned long long size = 0, resident = 0;
  const int n = std::fscanf(f, "%llu %llu", &size, &resident);
  std::fclose(f);
  const long page = ::sysconf(_SC_PAGESIZE);
  return n == 2 && page > 0 ? uint64_t(resident) * uint64_t(page) : 0;
}

}  // namespace esam::session
