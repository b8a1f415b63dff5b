// Fuzz target: VTK XML files (.vtu and the kinds the root element names).
#include "fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static tetcast::fuzz::ScratchFile file(".vtu");
  tetcast::fuzz::read_and_split(file.write(data, size));
  return 0;
}
