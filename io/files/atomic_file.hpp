#pragma once
// Publishing files atomically: a file is written under a temporary
// name in its final directory, closed and fsynced, then renamed over the final name, and the
// directory is fsynced so that the rename itself survives a power cut. Readers see the old file
// or the new one, never a torn one.
#include <string>

namespace curio {

// fsync a file or (directory = true) a directory; throws curio::Error naming the path
void fsync_path(const std::string& path, bool directory);
// the directory holding path ("." for a bare file name)
std::string parent_dir(const std::string& path);
// fsync tmp, rename it over path and fsync the directory; on failure tmp is removed and
// curio::Error names both paths. tmp must be closed and in path's directory.
void publish_file(const std::string& tmp, const std::string& path);
// write `text` to path.tmp.<pid> and publish it over path; a failed write (its errno named, so a
// full disk reads as one: storage_problem) leaves neither file
void publish_text(const std::string& path, const std::string& text);
// the whole of a regular file; anything else (a FIFO, socket, device or directory: reading one
// would block or mean nothing) and an unreadable file are errors naming `what` and the path
std::string read_regular_file(const std::string& path, const std::string& what);

}  // namespace curio
