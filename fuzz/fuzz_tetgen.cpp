// Fuzz target: TetGen .node/.ele pairs. The input is the .node file, a line
// "%%ele" and the .ele file (without the separator, all of it is the .node
// file and the .ele file is empty).
#include <string_view>

#include "fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static tetcast::fuzz::ScratchFile node(".node");
  static tetcast::fuzz::ScratchFile ele(".ele");
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  constexpr std::string_view kSeparator = "\n%%ele\n";
  const size_t at = input.find(kSeparator);
  const std::string_view first = input.substr(0, at);
  const std::string_view second = at == std::string_view::npos ? std::string_view() : input.substr(at + kSeparator.size());
  node.write(reinterpret_cast<const uint8_t*>(first.data()), first.size());
  tetcast::fuzz::read_and_split(ele.write(reinterpret_cast<const uint8_t*>(second.data()), second.size()));
  return 0;
}
