// The instruction set of a frame's kernels: the public names and checks,
// and the choice for one mesh.
#include "render/isa_choice.hpp"

#include <string>

#include "tetcast/error.hpp"

namespace tetcast {
namespace {

simd::Isa kernel_isa(Isa isa) {
  switch (isa) {
    case Isa::sse4: return simd::Isa::sse4;
    case Isa::avx2: return simd::Isa::avx2;
    case Isa::avx512: return simd::Isa::avx512;
    case Isa::automatic: return simd::best_isa();
    default: return simd::Isa::scalar;
  }
}

}  // namespace

bool isa_supported(Isa isa) {
  return isa == Isa::automatic || isa == Isa::scalar || simd::cpu_supports(kernel_isa(isa));
}

Isa best_isa() {
  switch (simd::best_isa()) {
    case simd::Isa::avx512: return Isa::avx512;
    case simd::Isa::avx2: return Isa::avx2;
    case simd::Isa::sse4: return Isa::sse4;
    default: return Isa::scalar;
  }
}

const char* isa_name(Isa isa) {
  return isa == Isa::automatic ? "auto" : simd::isa_name(kernel_isa(isa));
}

const simd::PacketKernels* packet_kernels_for(Isa isa, const PreparedMesh& pm) {
  if (!isa_supported(isa))
    throw Error(std::string("instruction set ") + isa_name(isa) + " is not supported by this CPU");
  if (pm.mesh.tet_count() >= (uint64_t(1) << 29) || pm.mesh.point_count() >= (uint64_t(1) << 31)) {
    if (isa == Isa::automatic || isa == Isa::scalar) return nullptr;
    throw Error(std::string("instruction set ") + isa_name(isa) +
                ": the packet kernels take at most 2^29 tets; use scalar or auto");
  }
  return simd::packet_kernels(kernel_isa(isa));
}

}  // namespace tetcast
