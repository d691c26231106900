#include "io/files/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/error.hpp"

namespace curio {

void fsync_path(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) throw Error("cannot open " + path + " to fsync it: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw Error("fsync of " + path + " failed: " + std::strerror(err));
}

std::string parent_dir(const std::string& path) {
  const std::filesystem::path p = std::filesystem::path(path).parent_path();
  return p.empty() ? "." : p.string();
}

void publish_file(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  try {
    fsync_path(tmp, false);
  } catch (...) {
    std::filesystem::remove(tmp, ec);
    throw;
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw Error("cannot rename " + tmp + " to " + path + ": " + ec.message());
  }
  fsync_path(parent_dir(path), true);
}

void publish_text(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  std::FILE* out = std::fopen(tmp.c_str(), "w");
  if (!out) throw Error("cannot write " + tmp + ": " + std::strerror(errno));
  const bool wrote = std::fwrite(text.data(), 1, text.size(), out) == text.size() && std::fflush(out) == 0;
  const int err = errno;
  const bool closed = std::fclose(out) == 0;
  if (!wrote || !closed) {
    const int why = wrote ? errno : err;
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw Error("cannot write " + tmp + ": " + std::strerror(why));
  }
  publish_file(tmp, path);
}

std::string read_regular_file(const std::string& path, const std::string& what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw Error(what + " " + path + " cannot be read (" + std::strerror(errno) + ")");
  if (!S_ISREG(st.st_mode)) throw Error(what + " " + path + " is not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(what + " " + path + " cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace curio
