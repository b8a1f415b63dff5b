// The packet kernels, written once for the W = kLanes lanes of any
// instruction set and compiled once per instruction set of the table by
// kernels_<isa>.cpp (which defines TETCAST_KERNEL_ISA). What differs between
// instruction sets is in simd/vec.hpp. Interface and rules:
// simd/packet_kernels.hpp.
//
// The kernels live in the -inl headers below, each in the per-ISA namespace:
// edge tests, visibility, the transfer function, segment integration and the
// tile walker.
#include "simd/packet_kernels.hpp"
#include "simd/tile_walker-inl.hpp"
#include "simd/visibility_kernels-inl.hpp"

namespace tetcast::simd::TETCAST_KERNEL_ISA {

extern constinit const PacketKernels kKernels = {kIsa,
                                                  kLanes,
                                                  isa_name(kIsa),
                                                  &tile_hits<kLanes>,
                                                  &walk_tile<kLanes>,
                                                  &points_in_triangle<kLanes>,
                                                  &integrate_segments<kLanes>};

}  // namespace tetcast::simd::TETCAST_KERNEL_ISA
