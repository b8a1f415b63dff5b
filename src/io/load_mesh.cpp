// Opening a mesh file: reading it into memory and choosing the reader.
#include <algorithm>
#include <cstdint>
#include <cerrno>
#include <cstring>
#include <new>
#include <string_view>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "memory/memory_limit.hpp"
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

}  // namespace

FileContents::FileContents(const std::string& path) { open(path, SIZE_MAX); }

FileContents::FileContents(const std::string& path, size_t max_bytes) { open(path, max_bytes); }

void FileContents::open(const std::string& path, size_t max_bytes) {
  FileDescriptor file{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (file.fd < 0) cannot_open(path, errno);
  struct stat info {};
  if (::fstat(file.fd, &info) != 0) cannot_open(path, errno);
  // A directory opens fine on Linux; only reading it fails, so say it now.
  if (S_ISDIR(info.st_mode)) cannot_open(path, EISDIR);
  file_size_ = S_ISREG(info.st_mode) ? uint64_t(info.st_size) : 0;
  if (S_ISREG(info.st_mode) && info.st_size > 0) {
    // Mapping avoids copying the file and touching fresh memory for it.
    const size_t size = std::min<uint64_t>(uint64_t(info.st_size), max_bytes);
    void* p = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, file.fd, 0);
    if (p != MAP_FAILED) {
      mapping_ = p;
      data_ = static_cast<const char*>(p);
      size_ = size;
      return;
    }
  }
  read_all(path, file.fd, max_bytes);
  if (!S_ISREG(info.st_mode)) file_size_ = size_;
}

FileContents::~FileContents() {
  if (mapping_) ::munmap(mapping_, size_);
}

// The fallback for files that cannot be mapped: pipes, special files.
void FileContents::read_all(const std::string& path, int fd, size_t max_bytes) {
  copy_.resize(std::min<size_t>(1 << 16, max_bytes));
  size_t used = 0;
  while (used < max_bytes) {
    if (used == copy_.size()) copy_.resize(std::min(2 * copy_.size(), max_bytes));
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
  CellMesh cells = read_cells(path, options);
  // The readers checked their headers; this covers what the cells turned out
  // to be (structured blocks, polyhedra) before the tetrahedra are made.
  const uint64_t points = cells.x.size();
  const uint64_t count = cells.cell_count();
  const uint64_t connectivity = cells.structured() ? 8 * count : cells.connectivity.size();
  memory::require(path, memory::mesh_estimate(points, count, connectivity),
                  std::to_string(points) + " points and " + std::to_string(count) +
                      " cells: their tetrahedra with neighbours and the point arrays",
                  options.max_memory);
  try {
    return TetMesh::from_cells(std::move(cells), {options.scalar, options.cell_data});
  } catch (const std::bad_alloc&) {
    throw Error(path + ": out of memory while splitting the cells into tetrahedra (the limit is " +
                memory::format_bytes(memory::effective_limit(options.max_memory)) + ")");
  }
}

}  // namespace tetcast
