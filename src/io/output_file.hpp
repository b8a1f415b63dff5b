#pragma once
// The one way tetcast writes a file (images, converted meshes, statistics):
// all or nothing. The bytes go to a new temporary file beside the target;
// every write and the close are checked; the temporary is renamed onto the
// target only when all of it is written, and removed on any failure. Only
// regular files are written: a device, FIFO, socket or directory at the
// path is refused, and a symbolic link is followed (the file it names is
// replaced, the link stays).
#include <cstddef>
#include <string>
#include <string_view>

namespace tetcast {

class OutputFile {
 public:
  // Checks the target (as check_output_path) and creates the temporary.
  // Throws Error "PATH: cannot write: <reason>".
  explicit OutputFile(const std::string& path);
  ~OutputFile();  // removes the temporary unless commit() succeeded
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // Appends bytes; throws Error (e.g. "No space left on device", "File too
  // large") and removes the temporary on a failed or short write.
  void write(const void* data, size_t bytes);
  void write(std::string_view text) { write(text.data(), text.size()); }
  // Flushes to the disk, closes and renames onto the target; throws Error
  // and removes the temporary when any of it fails.
  void commit();
  // Removes the temporary (also what the destructor does).
  void discard() noexcept;

  const std::string& path() const { return path_; }  // as given

 private:
  [[noreturn]] void fail(const std::string& what, int error);

  std::string path_;    // as given, for messages
  std::string target_;  // the file replaced: path_ with symbolic links followed
  std::string temp_;
  int fd_ = -1;
};

// Throws Error "PATH: ..." unless PATH can be an output: a regular file,
// nothing yet (in a folder that exists), or a symbolic link to either. A
// NUL character in PATH is refused too (it would cut the name).
void check_output_path(const std::string& path);

// The file as a whole, through OutputFile.
void write_file(const std::string& path, std::string_view bytes);

}  // namespace tetcast
