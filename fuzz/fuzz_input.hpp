#pragma once
// What every fuzz target does: the input becomes a file with the reader's
// extension (readers are chosen by content, and some by extension), is
// read and split, and any tetcast::Error is a correct refusal. Anything
// else (a crash, a sanitizer report, another exception, a hang) is a bug.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "tetcast/error.hpp"
#include "tetcast/io.hpp"

namespace tetcast::fuzz {

// A private file for this process, removed when the run ends.
class ScratchFile {
 public:
  explicit ScratchFile(const std::string& extension) {
    const char* dir = std::getenv("TMPDIR");
    path_ = std::string(dir ? dir : "/tmp") + "/tetcast_fuzz_" + std::to_string(::getpid()) + extension;
  }
  ~ScratchFile() { std::remove(path_.c_str()); }
  const std::string& write(const uint8_t* data, size_t size) {
    FILE* f = std::fopen(path_.c_str(), "wb");
    if (!f) std::abort();
    if (size && std::fwrite(data, 1, size, f) != size) std::abort();
    std::fclose(f);
    return path_;
  }

 private:
  std::string path_;
};

// Reads `path` as a user's `tetcast render` would, refusals allowed.
// The memory limit is well under libFuzzer's -rss_limit_mb, so that a
// header asking for more is refused by the estimate (an Error) rather than
// stopping the run.
inline void read_and_split(const std::string& path, LoadOptions options = {}) {
  if (!options.max_memory) options.max_memory = uint64_t(1) << 30;
  try {
    (void)load_mesh(path, options);
  } catch (const Error&) {
  }
}

}  // namespace tetcast::fuzz
