// Opening a mesh file: reading it into memory and choosing the reader.
#include <algorithm>
#include <cstdint>
#include <cerrno>
#include <cstring>
#include <new>
#include <string_view>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/file_contents.hpp"
#include "memory/memory_limit.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"

namespace tetcast {

namespace {

[[noreturn]] void cannot_open(const std::string& path, int error) {
  throw Error(path + ": cannot open: " + std::strerror(error));
}

// What a file that is not regular is, for messages.
const char* file_kind(mode_t mode) {
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a file";
}

// The check of require_regular_file on a file's status.
void check_regular(const std::string& path, const struct stat& info) {
  if (S_ISDIR(info.st_mode)) cannot_open(path, EISDIR);
  if (!S_ISREG(info.st_mode))
    throw Error(path + ": not a regular file (" + file_kind(info.st_mode) +
                "); tetcast reads meshes and transfer functions from regular files only");
}

// Closes the descriptor on every path out of the constructor.
struct FileDescriptor {
  int fd;
  ~FileDescriptor() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

void require_regular_file(const std::string& path) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) cannot_open(path, errno);
  check_regular(path, info);
}

FileContents::FileContents(const std::string& path) { open(path, SIZE_MAX); }

FileContents::FileContents(const std::string& path, size_t max_bytes) { open(path, max_bytes); }

FileContents::FileContents(const std::string& path, Lazily) { open(path, SIZE_MAX, false); }

void FileContents::prefetch() const {
  if (!mapping_ || prefetched_) return;
  prefetched_ = true;
#ifdef MADV_POPULATE_READ
  if (::madvise(mapping_, size_, MADV_POPULATE_READ) == 0) return;  // Linux 5.14: read now, as MAP_POPULATE
#endif
  ::madvise(mapping_, size_, MADV_WILLNEED);  // else read ahead, in the background
}

void FileContents::open(const std::string& path, size_t max_bytes, bool populate) {
  // Without blocking: opening a FIFO waits for a writer. (A directory
  // opens fine on Linux; only reading it fails, so it is said now too.)
  FileDescriptor file{::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK)};
  if (file.fd < 0) cannot_open(path, errno);
  struct stat info {};
  if (::fstat(file.fd, &info) != 0) cannot_open(path, errno);
  check_regular(path, info);
  file_size_ = uint64_t(info.st_size);
  if (info.st_size > 0) {
    // Mapping avoids copying the file and touching fresh memory for it.
    const size_t size = std::min<uint64_t>(uint64_t(info.st_size), max_bytes);
    void* p = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE | (populate ? MAP_POPULATE : 0), file.fd, 0);
    if (p != MAP_FAILED) {
      mapping_ = p;
      data_ = static_cast<const char*>(p);
      size_ = size;
      return;
    }
  }
  read_all(path, file.fd, max_bytes);
}

namespace {

// The whole pages within [p, p + n).
std::pair<uintptr_t, uintptr_t> pages_within(const char* p, size_t n) {
  const uintptr_t page = uintptr_t(::sysconf(_SC_PAGESIZE));
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(p) + page - 1) & ~(page - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(p) + n) & ~(page - 1);
  return {begin, std::max(begin, end)};
}

}  // namespace

void FileContents::read_in(std::string_view part) const {
  if (!mapping_ || part.empty()) return;
  const uintptr_t page = uintptr_t(::sysconf(_SC_PAGESIZE));
  const uintptr_t begin = reinterpret_cast<uintptr_t>(part.data()) & ~(page - 1);
  const size_t length = size_t(reinterpret_cast<uintptr_t>(part.data()) + part.size() - begin);
#ifdef MADV_POPULATE_READ
  if (::madvise(reinterpret_cast<void*>(begin), length, MADV_POPULATE_READ) == 0) return;
#endif
  ::madvise(reinterpret_cast<void*>(begin), length, MADV_WILLNEED);
}

void FileContents::let_go(std::string_view part) const {
  if (!mapping_) return;  // (never on copied bytes: it would zero them)
  const auto [begin, end] = pages_within(part.data(), part.size());
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_DONTNEED);
}

FileContents::~FileContents() {
  if (mapping_) ::munmap(mapping_, size_);
}

// The fallback for files that cannot be mapped (empty ones, or where
// mapping fails).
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
  // Taken before the read: the read's own arrays are part of what the
  // estimate below counts, not a reason to shrink the limit.
  const memory::Limit limit = memory::limit_now(options.max_memory);
  CellMesh cells = read_cells(path, options);
  // The readers checked their headers; this covers what the cells turned out
  // to be (structured blocks, polyhedra) before the tetrahedra are made.
  const uint64_t points = cells.x.size();
  const uint64_t count = cells.cell_count();
  memory::require_within(path,
                         cells.structured() ? memory::grid_estimate(points, count)
                                            : memory::mesh_estimate(points, count, cells.connectivity.size()),
                         std::to_string(points) + " points and " + std::to_string(count) +
                             " cells: their tetrahedra with neighbours and the point arrays",
                         limit);
  // What the reader left out (elements of unknown types, arrays it could
  // not read) explains a mesh with nothing left to render: an error says it.
  const std::vector<std::string> warnings = cells.warnings;
  try {
    return TetMesh::from_cells(std::move(cells), {options.scalar, options.cell_data}, options.progress);
  } catch (const Error& e) {
    if (warnings.empty()) throw;
    std::string message = e.what();
    for (const std::string& w : warnings) message += "; " + w;
    throw Error(message);
  } catch (const std::bad_alloc&) {
    throw Error(path + ": out of memory while splitting the cells into tetrahedra (the limit is " +
                memory::format_bytes(limit.bytes) + ")");
  }
}

}  // namespace tetcast
