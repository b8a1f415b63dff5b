// The packet kernels for avx2: its lanes and compiler flags are in the table
// (tetcast/isa_table.def, which CMakeLists.txt reads); packet_kernels()
// calls them only when the CPU has it.
#define TETCAST_KERNEL_ISA avx2
#include "simd/kernels_impl.hpp"
