#pragma once
// One process per run directory: `curio train` and `curio resume` hold an advisory lock on
// DIR/lock (flock, exclusive) for their whole life, with their pid written in the file. The kernel
// drops the lock when the holder dies, however it dies, so a killed run resumes without clean-up;
// a second process on the same directory stops at once, naming the holder. (flock is advisory and
// local: on NFS it is emulated with fcntl locks, which also end with the process.)
#include <optional>
#include <string>

namespace curio {

class RunLock {
 public:
  // take DIR/lock or throw curio::Error "run directory DIR is in use by process PID"
  explicit RunLock(const std::string& dir);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

 private:
  int fd_ = -1;
};

// the pid holding DIR/lock, or nothing when no live process holds it
std::optional<long> run_lock_holder(const std::string& dir);

}  // namespace curio
