// Opening a mesh file: reading it into memory and choosing the reader.
#include <cctype>
#include <cerrno>
#include <cstring>
#include <string_view>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tetcast/error.hpp"
#include "tetcast/io.hpp"

namespace tetcast {

namespace {

[[noreturn]] void cannot_open(const std::string& path, int error) {
  throw Error(path + ": cannot open: " + std::strerror(error));
}

// Closes the descriptor on every path out of read_whole_file.
struct FileDescriptor {
  int fd;
  ~FileDescriptor() {
    if (fd >= 0) ::close(fd);
  }
};

bool has_vtk_extension(std::string_view path) {
  if (path.size() < 4) return false;
  std::string_view ext = path.substr(path.size() - 4);
  const char* want = ".vtk";
  for (int i = 0; i < 4; ++i)
    if (std::tolower(static_cast<unsigned char>(ext[i])) != want[i]) return false;
  return true;
}

}  // namespace

std::string read_whole_file(const std::string& path) {
  FileDescriptor file{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (file.fd < 0) cannot_open(path, errno);
  struct stat info {};
  if (::fstat(file.fd, &info) != 0) cannot_open(path, errno);
  // A directory opens fine on Linux; only reading it fails, so say it now.
  if (S_ISDIR(info.st_mode)) cannot_open(path, EISDIR);
  // One spare byte lets a regular file end with a read of 0 and no regrowth.
  std::string data(S_ISREG(info.st_mode) ? static_cast<size_t>(info.st_size) + 1 : 1 << 16, '\0');
  size_t used = 0;
  for (;;) {
    if (used == data.size()) data.resize(2 * data.size());
    const ssize_t n = ::read(file.fd, data.data() + used, data.size() - used);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error(path + ": cannot read: " + std::strerror(errno));
    }
    used += static_cast<size_t>(n);
  }
  data.resize(used);
  return data;
}

TetMesh load_mesh(const std::string& path, const LoadOptions& options) {
  if (options.q_file.empty() && has_vtk_extension(path)) return read_vtk(path, options.scalar);
  return read_plot3d(path, options.q_file, options.scalar);
}

}  // namespace tetcast
