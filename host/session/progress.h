#pragma once
// Progress of a run on stderr: on a terminal, one bar redrawn in place (frame i/N, frames/s, ETA);
// otherwise (a log, a pipe, CI) one plain line per frame.
#include <chrono>
#include <cstdio>
#include <string>

namespace esam::session {

class Progress {
 public:
  Progress(size_t total, std::FILE* out = stderr);
  // Frame `done` (1-based) finished; `detail` is the plain-mode line's tail.
  void update(size_t done, const std::string& detail);
  // Prints a message without breaking the bar (warnings).
  void message(const std::string& text);
  void finish();
  bool interactive() const { return tty_; }

 private:
  size_t total_;
  std::FILE* out_;
  bool tty_;
  bool bar_shown_ = false;
  std::chrono::steady_clock::time_point start_;
};

// "1:05" / "1:02:03".
std::string format_duration(double seconds);

}  // namespace esam::session
