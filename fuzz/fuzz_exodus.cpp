// Fuzz target: Exodus II files (netCDF classic and HDF5 containers).
#include "fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static tetcast::fuzz::ScratchFile file(".exo");
  tetcast::fuzz::read_and_split(file.write(data, size));
  return 0;
}
