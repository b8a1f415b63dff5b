// Fuzz target: legacy VTK files (.vtk).
#include "fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static tetcast::fuzz::ScratchFile file(".vtk");
  tetcast::fuzz::read_and_split(file.write(data, size));
  return 0;
}
