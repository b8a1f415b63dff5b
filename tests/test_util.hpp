#pragma once
// Small helpers shared by the tests: where the datasets are, and running
// the real command line.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

namespace tetcast::test {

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

// Runs `tetcast ARGS` through the shell, capturing both streams.
inline CommandResult run_cli(const std::string& args) {
  std::string command = std::string("'") + TETCAST_CLI_PATH + "' " + args + " 2>&1";
  CommandResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return result;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) result.output.append(buffer, n);
  int raw = pclose(pipe);
  result.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
  return result;
}

inline std::filesystem::path temp_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("tetcast_test_" + name + "_" +
                                                       std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace tetcast::test
