// HDF5 wrappers (hdf5.hpp), part four: read_in_child_first, the read of a file in a forked child
// before the in-process read, so that libhdf5's crash or endless loop on a damaged file becomes a
// named error instead of the process's end.
#include <sys/wait.h>
#include <unistd.h>

#if defined(__SANITIZE_ADDRESS__)
#define CURIO_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define CURIO_SANITIZED 1
#endif
#endif
#ifdef CURIO_SANITIZED
#include <sanitizer/common_interface_defs.h>
#endif

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "engine/error.hpp"
#include "io/files/hdf5.hpp"

namespace curio::h5 {

void read_in_child_first(const std::string& path, const std::function<void()>& read, unsigned seconds) {
  std::fflush(nullptr);
  if (const char* env = std::getenv("CURIO_HDF5_CHILD_SECONDS")) seconds = static_cast<unsigned>(std::atoi(env));
  if (seconds == 0) seconds = 1;
  const pid_t pid = ::fork();
  if (pid < 0) return;  // no child to spare: read in-process as before
  if (pid == 0) {
#ifdef CURIO_SANITIZED
    // a crash here is the file's, answered by the parent as a named error: no death callback
    // (libFuzzer's would record the input as a crash of the target)
    __sanitizer_set_death_callback(nullptr);
#endif
    // SIGALRM ends a read that loops: with its default action, whatever handler or mask the
    // parent had (libFuzzer installs one)
    std::signal(SIGALRM, SIG_DFL);
    sigset_t alarm_set;
    sigemptyset(&alarm_set);
    sigaddset(&alarm_set, SIGALRM);
    sigprocmask(SIG_UNBLOCK, &alarm_set, nullptr);
    ::alarm(seconds);
    try {
      read();
      ::_exit(0);
    } catch (const Error&) {
      ::_exit(2);
    } catch (...) {
      ::_exit(3);
    }
  }
  // the parent's own deadline too (a child that blocks SIGALRM after all): twice the child's
  int status = 0;
  bool timed_out = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2 * seconds + 1);
  while (true) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) return;  // not our child to wait for (SIGCHLD ignored): read in-process
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      timed_out = true;  // reported as the time limit below
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  // 0: read; 2: a curio::Error, which the in-process read throws again with its message. Any
  // other end is libhdf5's (a signal; under AddressSanitizer a crash exits 1)
  if (WIFEXITED(status) && (WEXITSTATUS(status) == 0 || WEXITSTATUS(status) == 2)) return;
  if (WIFEXITED(status))
    throw Error("file " + path + ": damaged: libhdf5 failed reading it (exit " + std::to_string(WEXITSTATUS(status)) + ")");
  const int sig = WTERMSIG(status);
  // SIGKILL that is not ours: the kernel's out-of-memory killer (the child's copy of a large
  // checkpoint's buffers), not the file: the in-process read decides
  if (sig == SIGKILL && !timed_out) {
    std::fprintf(stderr, "curio: note: the check of %s in a child process was killed (out of memory?); reading it directly\n",
                 path.c_str());
    return;
  }
  if (timed_out || sig == SIGALRM)
    throw Error("file " + path + ": damaged: libhdf5 did not finish reading it within " + std::to_string(seconds) + " s");
  throw Error("file " + path + ": damaged: libhdf5 crashed reading it (" + std::string(strsignal(sig)) + ")");
}

}  // namespace curio::h5
