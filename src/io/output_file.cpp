// OutputFile: a file written whole or not at all (output_file.hpp).
#include "io/output_file.hpp"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <ctime>

#include <fcntl.h>
#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tetcast/error.hpp"

namespace tetcast {
namespace {

std::string parent_of(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

std::string name_of(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

const char* kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

struct Target {
  std::string path;   // the file to replace, links followed
  bool exists = false;
  mode_t mode = 0;    // its permissions, kept by the new file
};

// The file `path` names, through any symbolic links (as open() would
// follow them), checked to be a regular file or nothing yet in a folder
// that exists. Throws Error naming `path`.
Target resolve(const std::string& path) {
  const std::string head = path + ": cannot write: ";
  if (path.empty()) throw Error("no output file given (an empty path)");
  if (path.find('\0') != std::string::npos)
    throw Error(path.substr(0, path.find('\0')) + "...: cannot write: the path contains a NUL character");
  Target t{path};
  for (int hops = 0;; ++hops) {
    struct stat st {};
    if (::lstat(t.path.c_str(), &st) != 0) {
      if (errno != ENOENT) throw Error(head + std::strerror(errno));
      break;  // a new file
    }
    if (S_ISLNK(st.st_mode)) {
      if (hops == 40) throw Error(head + std::strerror(ELOOP));
      std::string link(size_t(st.st_size > 0 ? st.st_size : 255) + 1, '\0');
      const ssize_t n = ::readlink(t.path.c_str(), link.data(), link.size());
      if (n < 0) throw Error(head + std::strerror(errno));
      link.resize(size_t(n));
      t.path = link.front() == '/' ? link : parent_of(t.path) + "/" + link;
      continue;
    }
    if (!S_ISREG(st.st_mode))
      throw Error(head + (t.path == path ? "it is " : "the link leads to " + t.path + ", ") + kind_of(st.st_mode) +
                  " (only regular files are written)");
    t.exists = true;
    t.mode = st.st_mode & 07777;
    return t;
  }
  struct stat dir {};
  const std::string folder = parent_of(t.path);
  if (::stat(folder.c_str(), &dir) != 0) throw Error(head + "the folder " + folder + ": " + std::strerror(errno));
  if (!S_ISDIR(dir.st_mode)) throw Error(head + folder + " is not a folder");
  return t;
}

// SIGXFSZ blocked in this thread while it writes: a write beyond the file
// size limit (RLIMIT_FSIZE) then fails with EFBIG, which is reported and
// cleaned up, instead of the signal killing the process and leaving the
// temporary behind. A signal the write raised is taken off this thread's
// pending set before the mask is restored.
class FileSizeSignalBlock {
 public:
  FileSizeSignalBlock() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGXFSZ);
    blocked_ = pthread_sigmask(SIG_BLOCK, &set, &old_) == 0;
  }
  ~FileSizeSignalBlock() {
    if (!blocked_) return;
    sigset_t pending;
    if (sigpending(&pending) == 0 && sigismember(&pending, SIGXFSZ) == 1 && !sigismember(&old_, SIGXFSZ)) {
      sigset_t set;
      sigemptyset(&set);
      sigaddset(&set, SIGXFSZ);
      const timespec none{0, 0};
      sigtimedwait(&set, nullptr, &none);
    }
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  FileSizeSignalBlock(const FileSizeSignalBlock&) = delete;
  FileSizeSignalBlock& operator=(const FileSizeSignalBlock&) = delete;

 private:
  sigset_t old_;
  bool blocked_ = false;
};

}  // namespace

void check_output_path(const std::string& path) { (void)resolve(path); }

OutputFile::OutputFile(const std::string& path) : path_(path) {
  const Target t = resolve(path);
  target_ = t.path;
  // A name no other writer uses: this process and a counter (threads may
  // write at once), and O_EXCL in case a stale file has it.
  static std::atomic<unsigned> counter{0};
  const std::string stem = parent_of(target_) + "/." + name_of(target_) + ".tmp-" + std::to_string(::getpid()) + "-";
  for (int attempt = 0; fd_ < 0; ++attempt) {
    temp_ = stem + std::to_string(counter++);
    fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ < 0 && (errno != EEXIST || attempt == 100)) {
      const int error = errno;
      temp_.clear();
      throw Error(path_ + ": cannot write: " + std::strerror(error));
    }
  }
  if (t.exists) (void)::fchmod(fd_, t.mode);  // best effort: the file keeps its permissions
}

OutputFile::~OutputFile() { discard(); }

void OutputFile::discard() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!temp_.empty()) ::unlink(temp_.c_str());
  temp_.clear();
}

void OutputFile::fail(const std::string& what, int error) {
  discard();
  throw Error(path_ + ": " + what + ": " + std::strerror(error));
}

void OutputFile::write(const void* data, size_t bytes) {
  if (fd_ < 0) throw Error(path_ + ": cannot write: the file is closed");
  FileSizeSignalBlock block;
  const char* p = static_cast<const char*>(data);
  while (bytes > 0) {
    const ssize_t n = ::write(fd_, p, bytes);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("cannot write", n < 0 ? errno : ENOSPC);  // 0: nothing written, no room
    p += n;
    bytes -= size_t(n);
  }
}

void OutputFile::commit() {
  if (fd_ < 0) throw Error(path_ + ": cannot write: the file is closed");
  const int fd = fd_;
  fd_ = -1;
  // close() reports errors a file system defers (NFS, quotas); the file
  // descriptor is gone after it either way.
  if (::close(fd) != 0 && errno != EINTR) fail("cannot write", errno);
  if (::rename(temp_.c_str(), target_.c_str()) != 0) fail("cannot move the finished file into place", errno);
  temp_.clear();
}

void write_file(const std::string& path, std::string_view bytes) {
  OutputFile out(path);
  out.write(bytes);
  out.commit();
}

}  // namespace tetcast
