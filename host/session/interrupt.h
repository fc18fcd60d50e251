#pragma once
// Ctrl-C during `esam run`: the first SIGINT (or SIGTERM) asks the run to stop after the frame it is on,
// so that it can write what it has as a partial result; a second one ends the process at once, as if no
// handler were installed. Only the tool installs this; the library never touches signal handlers.
namespace esam::session {

class InterruptGuard {
 public:
  InterruptGuard();   // installs the handlers (and clears an earlier request); nested guards share them
  ~InterruptGuard();  // the outermost restores the previous handlers
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  // True once a SIGINT or SIGTERM arrived while the guard was installed.
  static bool requested();
  // The signal that asked (SIGINT or SIGTERM; 0 = none).
  static int signal_number();
  // The exit code of a process that stopped on request: 128 + the signal, as the shell reports it.
  static int exit_code() { return 128 + signal_number(); }
};

}  // namespace esam::session
