// The packet kernels for avx512 (16 float lanes); compiled with that
// instruction set's flags (CMakeLists.txt) and called only when
// packet_kernels() has checked that the CPU supports it.
#define TETCAST_ISA_NAMESPACE avx512
#define TETCAST_ISA_ID 3
#define TETCAST_ISA_NAME "avx512"
#define TETCAST_LANES 16
#include "simd/kernels_impl.hpp"
