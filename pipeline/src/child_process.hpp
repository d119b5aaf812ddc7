// Starting a helper program (the pictures of an oedometer run) without a shell.
//
// run_process starts argv[0] with the arguments exactly as given (posix_spawn: no shell, so a
// path with quotes, spaces, `$()` or newlines is a plain path and can never run a command),
// sends its stdout and stderr to a log file and its stdin from /dev/null, waits for it and
// reports how it ended. std::system and popen would go through /bin/sh and must not be used.
// Internal to pipeline/src.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace fracture::pipeline::detail {

struct ProcessResult {
  bool started = false; ///< the program could be started
  int exit_code = -1;   ///< when it exited
  int signal = 0;       ///< when a signal ended it
  std::string error;    ///< why it could not be started
  bool ok() const { return started && signal == 0 && exit_code == 0; }
  /// "exit 0", "exit 2", "killed by signal 9", "not started: <error>".
  std::string describe() const;
};

// argv[0]: a path (or a name looked up in PATH when it has no '/'). `log_file` (stdout, and
// stderr unless `stderr_file` is given) is truncated.
ProcessResult run_process(const std::vector<std::string>& argv,
                          const std::filesystem::path& log_file,
                          const std::filesystem::path& stderr_file = {});

} // namespace fracture::pipeline::detail
