#pragma once
// The command line's progress: one line on standard error, redrawn in
// place with \r as a stage goes and cleared when it ends, drawn only when
// standard error is a terminal (never into files, pipes or --stats-json).
#include <string>
#include <string_view>

#include "tetcast/progress.hpp"

namespace tetcast::cli {

class ProgressLine {
 public:
  // `wanted`: false for --no-progress.
  explicit ProgressLine(bool wanted);
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  // The callback for LoadOptions, PrepareOptions and RenderOptions; empty
  // when nothing is drawn, so the library does not even count.
  Progress callback();
  // Erases the line if one is drawn (before an error message, say).
  void clear();

 private:
  void draw(std::string_view stage, double fraction);

  bool on_;
  bool drawn_ = false;
};

}  // namespace tetcast::cli
