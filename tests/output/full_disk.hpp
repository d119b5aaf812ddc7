// A full disk for one scope, without root or a mount: RLIMIT_FSIZE caps the size of any file
// this process writes, so a write past the cap fails with EFBIG exactly as one past the end of
// a full file system fails with ENOSPC (SIGXFSZ, which would kill the process, is ignored).
#pragma once

#include <csignal>

#include <sys/resource.h>

namespace fracture::testing {

class FullDisk {
public:
  explicit FullDisk(rlim_t bytes) {
    previous_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    ::getrlimit(RLIMIT_FSIZE, &previous_);
    rlimit capped = previous_;
    capped.rlim_cur = bytes;
    ::setrlimit(RLIMIT_FSIZE, &capped);
  }
  ~FullDisk() {
    ::setrlimit(RLIMIT_FSIZE, &previous_);
    std::signal(SIGXFSZ, previous_handler_);
  }
  FullDisk(const FullDisk&) = delete;
  FullDisk& operator=(const FullDisk&) = delete;

private:
  rlimit previous_{};
  void (*previous_handler_)(int) = nullptr;
};

} // namespace fracture::testing
