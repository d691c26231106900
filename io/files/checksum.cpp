#include "io/files/checksum.hpp"

#include <fcntl.h>
#include <openssl/evp.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <sstream>
#include <string_view>
#include <thread>
#include <vector>

#include "engine/error.hpp"

namespace curio {
namespace {

constexpr std::size_t kBlock = 1 << 20;
constexpr std::string_view kMagic = "curio-seal 1\n";
constexpr std::array<unsigned char, 8> kHdf5Signature{0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

std::string hex(const unsigned char* d, unsigned n) {
  static const char* digits = "0123456789abcdef";
  std::string s(2 * n, '0');
  for (unsigned i = 0; i < n; ++i) {
    s[2 * i] = digits[d[i] >> 4];
    s[2 * i + 1] = digits[d[i] & 15];
  }
  return s;
}

void sha256_raw(const void* data, std::size_t n, unsigned char out[32]) {
  unsigned int len = 0;
  if (EVP_Digest(data, n, out, &len, EVP_sha256(), nullptr) != 1 || len != 32) throw Error("SHA-256 failed (OpenSSL)");
}

// a read-only mapping of a whole file (empty files map to nothing)
struct Mapping {
  int fd = -1;
  std::size_t size = 0;
  void* data = nullptr;
  Mapping(const std::string& path, bool writable) {
    fd = ::open(path.c_str(), writable ? O_RDWR : O_RDONLY);
    if (fd < 0) throw Error("file " + path + ": cannot open (" + std::strerror(errno) + ")");
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
      ::close(fd);
      throw Error("file " + path + ": cannot stat (" + std::strerror(errno) + ")");
    }
    if (S_ISDIR(st.st_mode)) {
      ::close(fd);
      throw Error("file " + path + ": is a directory, not a file");
    }
    size = static_cast<std::size_t>(st.st_size);
    if (size > 0) {
      data = ::mmap(nullptr, size, PROT_READ, MAP_SHARED, fd, 0);
      if (data == MAP_FAILED) {
        data = nullptr;
        ::close(fd);
        throw Error("file " + path + ": cannot map (" + std::strerror(errno) + ")");
      }
      ::madvise(data, size, MADV_SEQUENTIAL);
    }
  }
  ~Mapping() {
    if (data) ::munmap(data, size);
    if (fd >= 0) ::close(fd);
  }
  const unsigned char* bytes() const { return static_cast<const unsigned char*>(data); }
};

// SHA-256 over the SHA-256s of the 1 MiB blocks of [begin, end), blocks hashed in parallel
std::string block_digest(const unsigned char* begin, std::size_t n) {
  const std::size_t n_blocks = (n + kBlock - 1) / kBlock;
  std::vector<unsigned char> digests(32 * n_blocks);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_blocks), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t b = r.begin(); b != r.end(); ++b) {
      const std::size_t len = std::min(kBlock, n - b * kBlock);
      sha256_raw(begin + b * kBlock, len, digests.data() + 32 * b);
    }
  });
  unsigned char out[32];
  sha256_raw(digests.data(), digests.size(), out);
  return hex(out, 32);
}

struct Seal {
  std::uint64_t bytes = 0;
  std::string digest;
};

std::string seal_text(const Seal& s) {
  std::ostringstream o;
  o << kMagic << "checksum sha256-blocks-1MiB\nbytes " << s.bytes << "\ndigest " << s.digest << "\n";
  return o.str();
}

// parse the seal header; false when the text is not a well-formed seal
bool parse_seal(const unsigned char* p, std::size_t n, Seal& out) {
  const std::string_view text(reinterpret_cast<const char*>(p), std::min(n, kSealBytes));
  const std::size_t end = text.find('\0');
  std::istringstream in(std::string(text.substr(0, end)));
  std::string magic, version, key, algo;
  if (!(in >> magic >> version) || magic != "curio-seal" || version != "1") return false;
  if (!(in >> key >> algo) || key != "checksum" || algo != "sha256-blocks-1MiB") return false;
  if (!(in >> key >> out.bytes) || key != "bytes") return false;
  if (!(in >> key >> out.digest) || key != "digest" || out.digest.size() != 64) return false;
  return out.digest.find_first_not_of("0123456789abcdef") == std::string::npos;
}

}  // namespace

std::string sha256_hex(std::span<const std::byte> bytes) {
  unsigned char out[32];
  sha256_raw(bytes.data(), bytes.size(), out);
  return hex(out, 32);
}

Sha256::Sha256() : ctx_(EVP_MD_CTX_new()) {
  if (!ctx_ || EVP_DigestInit_ex(static_cast<EVP_MD_CTX*>(ctx_), EVP_sha256(), nullptr) != 1)
    throw Error("SHA-256 init failed (OpenSSL)");
}
Sha256::~Sha256() { EVP_MD_CTX_free(static_cast<EVP_MD_CTX*>(ctx_)); }
void Sha256::update(const void* data, std::size_t n) {
  if (EVP_DigestUpdate(static_cast<EVP_MD_CTX*>(ctx_), data, n) != 1) throw Error("SHA-256 update failed (OpenSSL)");
}
std::string Sha256::hex_digest() {
  unsigned char out[32];
  unsigned int len = 0;
  if (EVP_DigestFinal_ex(static_cast<EVP_MD_CTX*>(ctx_), out, &len) != 1) throw Error("SHA-256 final failed (OpenSSL)");
  return hex(out, len);
}

FileKind probe_file(const std::string& path) {
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer forever
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK);
  if (fd < 0) throw Error("file " + path + ": cannot open (" + std::strerror(errno) + ")");
  struct stat st {};
  const bool is_dir = ::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode);
  if (!is_dir && !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw Error("file " + path + ": is not a regular file (a FIFO, socket or device)");
  }
  auto read_at = [&](off_t off, unsigned char* buf, std::size_t n) {
    return ::pread(fd, buf, n, off) == static_cast<ssize_t>(n);
  };
  FileKind kind = FileKind::kNotHdf5;
  unsigned char head[16]{};
  if (!is_dir && read_at(0, head, kMagic.size()) &&
      std::memcmp(head, kMagic.data(), kMagic.size()) == 0) {
    kind = FileKind::kSealed;
  } else if (!is_dir) {
    // HDF5 looks for its signature at 0, 512, 1024, 2048, ... (user blocks)
    for (off_t off = 0; off < st.st_size; off = off == 0 ? 512 : off * 2) {
      unsigned char sig[8];
      if (!read_at(off, sig, 8)) break;
      if (std::memcmp(sig, kHdf5Signature.data(), 8) == 0) {
        kind = FileKind::kHdf5;
        break;
      }
    }
  }
  ::close(fd);
  if (is_dir) throw Error("file " + path + ": is a directory, not a file");
  return kind;
}

void seal_file(const std::string& path) {
  Mapping m(path, /*writable=*/true);
  if (m.size < kSealBytes + kHdf5Signature.size() ||
      std::memcmp(m.bytes() + kSealBytes, kHdf5Signature.data(), kHdf5Signature.size()) != 0)
    throw Error("file " + path + ": cannot seal: not an HDF5 file with a " + std::to_string(kSealBytes) + "-byte user block");
  // the data goes to disk while the cores hash it from the page cache
  int fsync_rc = 0;
  std::thread syncer([&] { fsync_rc = ::fsync(m.fd) == 0 ? 0 : errno; });
  Seal s;
  s.bytes = m.size;
  try {
    s.digest = block_digest(m.bytes() + kSealBytes, m.size - kSealBytes);
  } catch (...) {
    syncer.join();
    throw;
  }
  syncer.join();
  if (fsync_rc != 0) throw Error("file " + path + ": fsync failed (" + std::strerror(fsync_rc) + ")");
  const std::string text = seal_text(s);
  if (::pwrite(m.fd, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size()) || ::fsync(m.fd) != 0)
    throw Error("file " + path + ": cannot write its seal (" + std::strerror(errno) + ")");
}

void verify_seal(const std::string& path) {
  Mapping m(path, /*writable=*/false);
  Seal s;
  if (m.size < kSealBytes || !parse_seal(m.bytes(), m.size, s))
    throw Error("file " + path + ": has no valid curio seal (not a curio checkpoint or policy file, or its header is damaged)");
  if (s.bytes != m.size)
    throw Error("file " + path + ": is " + std::to_string(m.size) + " bytes but was written with " +
                std::to_string(s.bytes) + (m.size < s.bytes ? " (truncated)" : " (extended)"));
  const std::string digest = block_digest(m.bytes() + kSealBytes, m.size - kSealBytes);
  if (digest != s.digest)
    throw Error("file " + path + ": checksum mismatch (stored " + s.digest.substr(0, 16) + "..., computed " +
                digest.substr(0, 16) + "...): the file is corrupt");
  if (std::memcmp(m.bytes() + kSealBytes, kHdf5Signature.data(), kHdf5Signature.size()) != 0)
    throw Error("file " + path + ": sealed, but no HDF5 signature after the user block");
}

}  // namespace curio
