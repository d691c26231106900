#pragma once
// Checksums of curio's files, and the seal that lets a loader verify a file before libhdf5 reads
// a byte of it (libhdf5 can crash or loop on malformed input: tests/fuzz/README.md).
//
// A sealed file is an HDF5 file created with a 4 KiB user block (bytes HDF5 skips). After the
// file is closed, seal_file() writes into that block, as text:
//   curio-seal 1
//   checksum sha256-blocks-1MiB
//   bytes <total file size>
//   digest <64 hex digits>
// where the digest is the SHA-256 of the concatenated SHA-256s of the 1 MiB blocks of the file
// after the user block (the last block may be shorter). Hashing blocks separately lets every
// core work on one file (SHA-256 runs at about 1.6 GB/s per core here, slower than reading a file
// from the page cache), and the result still depends on the bytes alone, never on the thread
// count. h5py opens sealed files as usual: the user block is part of the HDF5 format.
//
// SHA-256 comes from OpenSSL's libcrypto (Debian's libssl-dev): a vetted implementation with the
// CPU's SHA extensions, rather than a hand-written one.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace curio {

inline constexpr std::size_t kSealBytes = 4096;  // the user block

// SHA-256 of bytes, as 64 lowercase hex digits
std::string sha256_hex(std::span<const std::byte> bytes);

// incremental SHA-256 (OpenSSL EVP behind a small RAII type)
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(const void* data, std::size_t n);
  std::string hex_digest();  // finishes; the object may not be updated afterwards

 private:
  void* ctx_;
};

// what the first bytes of a file say it is
enum class FileKind {
  kSealed,        // a curio seal in the user block (checkpoint, policy.h5)
  kHdf5,          // an HDF5 file without a seal (curves.h5, a replay snapshot, study.h5, a file
                  // from another tool)
  kNotHdf5,       // neither (too short, text, random bytes ...)
};
FileKind probe_file(const std::string& path);

// write the seal into a closed file made with a kSealBytes user block and fsync it. Throws
// curio::Error naming the file when the file is shorter than the user block or writing fails.
void seal_file(const std::string& path);

// check the seal against the bytes; throws curio::Error naming the file and what is wrong
// (not sealed, truncated or extended, checksum mismatch)
void verify_seal(const std::string& path);

}  // namespace curio
