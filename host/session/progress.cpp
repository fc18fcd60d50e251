#include "session/progress.h"

#include <cmath>

#include <unistd.h>

namespace esam::session {

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

Progress::Progress(size_t total, std::FILE* out)
    : total_(total), out_(out), tty_(::isatty(::fileno(out)) != 0), start_(std::chrono::steady_clock::now()) {}

void Progress::update(size_t done, const std::string& detail) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double fps = elapsed > 0 ? double(done) / elapsed : 0;
  const double eta = fps > 0 ? double(total_ - done) / fps : NAN;
  if (!tty_) {
    std::fprintf(out_, "frame %zu/%zu  %.2f frames/s  %s\n", done, total_, fps, detail.c_str());
    std::fflush(out_);
    return;
  }
  const int width = 30, filled = total_ ? int(double(width) * double(done) / double(total_)) : width;
  std::string bar(size_t(filled), '#');
  bar.resize(size_t(width), '-');
  std::fprintf(out_, "\r[%s] %zu/%zu frames  %.2f frames/s  ETA %s   ", bar.c_str(), done, total_, fps,
               format_duration(eta).c_str());
  std::fflush(out_);
  bar_shown_ = true;
}

void Progress::message(const std::string& text) {
  if (tty_ && bar_shown_) std::fprintf(out_, "\r\033[K");
  std::fprintf(out_, "%s\n", text.c_str());
  std::fflush(out_);
}

void Progress::finish() {
  if (tty_ && bar_shown_) std::fprintf(out_, "\n");
  bar_shown_ = false;
  std::fflush(out_);
}

}  // namespace esam::session
