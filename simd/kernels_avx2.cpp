// The packet kernels for avx2 (8 float lanes); compiled with that
// instruction set's flags (CMakeLists.txt) and called only when
// packet_kernels() has checked that the CPU supports it.
#define TETCAST_ISA_NAMESPACE avx2
#define TETCAST_ISA_ID 2
#define TETCAST_ISA_NAME "avx2"
#define TETCAST_LANES 8
#include "simd/kernels_impl.hpp"
