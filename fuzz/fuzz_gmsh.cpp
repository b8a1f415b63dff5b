// Fuzz target: Gmsh MSH files (.msh), with a time step chosen from the input.
#include "fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static tetcast::fuzz::ScratchFile file(".msh");
  tetcast::LoadOptions options;
  // The last byte picks the time step (-1 = the last, 0, 1, ...), so the
  // step selection is fuzzed too; the file still has every byte.
  if (size) options.time_step = int(data[size - 1] % 4) - 1;
  tetcast::fuzz::read_and_split(file.write(data, size), options);
  return 0;
}
