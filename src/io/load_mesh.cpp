// Opening a mesh file: reading it into memory and choosing the reader.
#include <cctype>
#include <cerrno>
#include <cstring>
#include <string_view>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tetcast/error.hpp"
#include "tetcast/io.hpp"

namespace tetcast {

namespace {

[[noreturn]] void cannot_open(const std::string& path, int error) {
  throw Error(path + ": cannot open: " + std::strerror(error));
}

// Closes the descriptor on every path out of the constructor.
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

FileContents::FileContents(const std::string& path) {
  FileDescriptor file{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (file.fd < 0) cannot_open(path, errno);
  struct stat info {};
  if (::fstat(file.fd, &info) != 0) cannot_open(path, errno);
  // A directory opens fine on Linux; only reading it fails, so say it now.
  if (S_ISDIR(info.st_mode)) cannot_open(path, EISDIR);
  if (S_ISREG(info.st_mode) && info.st_size > 0) {
    // Mapping avoids copying the file and touching fresh memory for it.
    void* p = ::mmap(nullptr, static_cast<size_t>(info.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, file.fd, 0);
    if (p != MAP_FAILED) {
      mapping_ = p;
      data_ = static_cast<const char*>(p);
      size_ = static_cast<size_t>(info.st_size);
      return;
    }
  }
  read_all(path, file.fd);
}

FileContents::~FileContents() {
  if (mapping_) ::munmap(mapping_, size_);
}

// The fallback for files that cannot be mapped: pipes, special files.
void FileContents::read_all(const std::string& path, int fd) {
  copy_.resize(1 << 16);
  size_t used = 0;
  for (;;) {
    if (used == copy_.size()) copy_.resize(2 * copy_.size());
    const ssize_t n = ::read(fd, copy_.data() + used, copy_.size() - used);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error(path + ": cannot read: " + std::strerror(errno));
    }
    used += static_cast<size_t>(n);
  }
  copy_.resize(used);
  data_ = copy_.data();
  size_ = used;
}

TetMesh load_mesh(const std::string& path, const LoadOptions& options) {
  if (options.q_file.empty() && has_vtk_extension(path)) return read_vtk(path, options.scalar);
  return read_plot3d(path, options.q_file, options.scalar);
}

}  // namespace tetcast
