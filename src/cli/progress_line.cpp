#include "cli/progress_line.hpp"

#include <cstdio>
#include <string>

#include <unistd.h>

namespace tetcast::cli {

namespace {

// The words a user sees for the library's stage names.
const char* stage_text(std::string_view stage) {
  if (stage == "read") return "reading";
  if (stage == "split") return "splitting cells into tets";
  if (stage == "prepare") return "preparing (Prep.I)";
  if (stage == "frame") return "rendering";
  return "working";
}

}  // namespace

ProgressLine::ProgressLine(bool wanted) : on_(wanted && ::isatty(STDERR_FILENO) == 1) {}

Progress ProgressLine::callback() {
  if (!on_) return {};
  return [this](std::string_view stage, double fraction) { draw(stage, fraction); };
}

void ProgressLine::draw(std::string_view stage, double fraction) {
  // Each stage ends by clearing its line: what is printed between stages
  // (warnings, "wrote ...") starts on a clean line.
  if (fraction >= 1) return clear();
  constexpr int kWidth = 30;
  const int filled = int(kWidth * fraction);
  std::fprintf(stderr, "\rtetcast: [%s%s] %3d%% %s\x1b[K", std::string(size_t(filled), '#').c_str(),
               std::string(size_t(kWidth - filled), ' ').c_str(), int(100 * fraction), stage_text(stage));
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressLine::clear() {
  if (!drawn_) return;
  std::fprintf(stderr, "\r\x1b[K");
  std::fflush(stderr);
  drawn_ = false;
}

}  // namespace tetcast::cli
