#pragma once
// Small helpers shared by the tests: where the datasets are, and running
// the real command line.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

// Defined in builds with AddressSanitizer or ThreadSanitizer, whose
// quarantine and shadow memory make resident-memory and address-space
// figures meaningless.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define TETCAST_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define TETCAST_TEST_SANITIZED 1
#endif
#endif

namespace tetcast::test {

// A shell prefix that caps a command's address space at `kib` KiB, or
// nothing under the sanitizers (their shadow memory reserves terabytes of
// address space: the command could not start).
inline std::string address_space_cap(unsigned long kib) {
#ifdef TETCAST_TEST_SANITIZED
  (void)kib;
  return "";
#else
  return "ulimit -v " + std::to_string(kib) + "; ";
#endif
}

// TETCAST_DATA, else ../shared/data beside the source tree.
inline std::filesystem::path data_dir() {
  if (const char* env = std::getenv("TETCAST_DATA")) return env;
  return std::filesystem::path(TETCAST_SOURCE_DIR) / ".." / "shared" / "data";
}

inline bool have_data(const std::string& relative) {
  return std::filesystem::exists(data_dir() / relative);
}

#define TETCAST_REQUIRE_DATA(rel)                                        \
  do {                                                                  \
    if (!::tetcast::test::have_data(rel)) GTEST_SKIP() << "no dataset " << rel; \
  } while (0)

struct CommandResult {
  int status = -1;
  std::string output;  // stdout and stderr together
};

// Runs a shell command, capturing its standard output (and standard
// error where the command redirects it there); status is the exit code,
// or 128 + the signal.
inline CommandResult run_command(const std::string& command) {
  CommandResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return result;
  char buffer[65536];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) result.output.append(buffer, n);
  int raw = pclose(pipe);
  result.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
  return result;
}

// Runs `tetcast ARGS` through the shell, capturing both streams.
inline CommandResult run_cli(const std::string& args) {
  return run_command(std::string("'") + TETCAST_CLI_PATH + "' " + args + " 2>&1");
}

// Debian's python3 (or the one on PATH) if it imports `modules` (e.g.
// "meshio, numpy"), else empty: the python3 first on PATH may be another
// interpreter without Debian's packages.
inline std::string python_with(const std::string& modules) {
  for (const char* p : {"/usr/bin/python3", "python3"})
    if (std::system((std::string(p) + " -c 'import " + modules + "' >/dev/null 2>&1").c_str()) == 0) return p;
  return {};
}

inline bool have_program(const std::string& name) {
  return std::system(("command -v " + name + " >/dev/null 2>&1").c_str()) == 0;
}

inline void write_file(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

inline std::filesystem::path temp_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("tetcast_test_" + name + "_" +
                                                       std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace tetcast::test
