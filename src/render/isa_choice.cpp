// The instruction set of a frame's kernels, for one mesh (the names and
// CPU checks are the table's: tetcast/isa.hpp, simd/dispatch.cpp).
#include "render/isa_choice.hpp"

#include <string>

#include "tetcast/error.hpp"

namespace tetcast {

const simd::PacketKernels* packet_kernels_for(Isa isa, const PreparedMesh& pm) {
  if (!isa_supported(isa))
    throw Error(std::string("instruction set ") + isa_name(isa) + " is not supported by this CPU");
  if (pm.mesh.tet_count() >= (uint64_t(1) << 29) || pm.mesh.point_count() >= (uint64_t(1) << 31)) {
    if (isa == Isa::automatic || isa == Isa::scalar) return nullptr;
    throw Error(std::string("instruction set ") + isa_name(isa) +
                ": the packet kernels take at most 2^29 tets; use scalar or auto");
  }
  return simd::packet_kernels(isa == Isa::automatic ? best_isa() : isa);
}

}  // namespace tetcast
