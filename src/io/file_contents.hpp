#pragma once
// Files as the readers see them.
#include <cstdint>
#include <string>
#include <string_view>

namespace tetcast {

// The whole content of a file, for the readers: mapped read-only when
// possible (much cheaper than copying). Throws Error "PATH: cannot open:
// <reason>" if it is missing, unreadable or a directory, and refuses files
// that are not regular as require_regular_file does (opened without
// blocking, so a FIFO with no writer does not hang).
class FileContents {
 public:
  explicit FileContents(const std::string& path);
  // Only the first `max_bytes` bytes (for recognising a file's format).
  FileContents(const std::string& path, size_t max_bytes);
  // Lazily: mapped without reading the file in first, so that a reader can
  // check the counts its header declares before the data is read (a
  // mapped file's pages are read as they are touched); prefetch() then
  // reads the rest ahead in one go.
  struct Lazily {};
  FileContents(const std::string& path, Lazily);
  ~FileContents();
  FileContents(const FileContents&) = delete;
  FileContents& operator=(const FileContents&) = delete;

  std::string_view bytes() const { return {data_, size_}; }
  void prefetch() const;
  // For a reader that goes through the file once, a part at a time: reads
  // `part` (of bytes()) in now, and lets it go once used, so that the
  // process holds the arrays it makes and the part it is at, not the whole
  // file as well (the pages stay in the system's cache). Nothing happens
  // for a file that is not mapped.
  void read_in(std::string_view part) const;
  void let_go(std::string_view part) const;
  uint64_t file_size() const { return file_size_; }  // the whole file's

 private:
  void open(const std::string& path, size_t max_bytes, bool populate = true);
  void read_all(const std::string& path, int fd, size_t max_bytes);

  const char* data_ = "";
  size_t size_ = 0;
  uint64_t file_size_ = 0;
  void* mapping_ = nullptr;  // unmapped by the destructor
  std::string copy_;         // used when the file cannot be mapped (a pipe)
  mutable bool prefetched_ = false;  // (a file of many pieces reads ahead once)
};

}  // namespace tetcast
