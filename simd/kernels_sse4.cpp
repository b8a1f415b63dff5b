// The packet kernels for sse4 (4 float lanes); compiled with that
// instruction set's flags (CMakeLists.txt) and called only when
// packet_kernels() has checked that the CPU supports it.
#define TETCAST_ISA_NAMESPACE sse4
#define TETCAST_ISA_ID 1
#define TETCAST_ISA_NAME "sse4"
#define TETCAST_LANES 4
#include "simd/kernels_impl.hpp"
