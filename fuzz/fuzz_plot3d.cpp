// Fuzz target: PLOT3D grid and q files. The input is the grid, then the
// bytes "Q3D!" and the q file (without them: a grid with no q file).
#include <string_view>

#include "fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static tetcast::fuzz::ScratchFile grid(".xyz");
  static tetcast::fuzz::ScratchFile q(".q");
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  constexpr std::string_view kSeparator = "Q3D!";
  const size_t at = input.find(kSeparator);
  const std::string_view first = input.substr(0, at);
  tetcast::LoadOptions options;
  if (at != std::string_view::npos) {
    const std::string_view second = input.substr(at + kSeparator.size());
    options.q_file = q.write(reinterpret_cast<const uint8_t*>(second.data()), second.size());
  }
  tetcast::fuzz::read_and_split(grid.write(reinterpret_cast<const uint8_t*>(first.data()), first.size()), options);
  return 0;
}
