// Run-time choice of the packet kernels from the CPU's features.
#include "simd/packet_kernels.hpp"

namespace tetcast::simd {

namespace sse4 { extern const PacketKernels kKernels; }
namespace avx2 { extern const PacketKernels kKernels; }
namespace avx512 { extern const PacketKernels kKernels; }

bool cpu_supports(Isa isa) {
  // __builtin_cpu_supports also checks that the OS saves the wider
  // registers (XCR0), not only the CPUID bits. The init makes it safe to
  // call from a static initialiser too.
  __builtin_cpu_init();
  switch (isa) {
    case Isa::scalar: return true;
    case Isa::sse4: return __builtin_cpu_supports("sse4.2");
    case Isa::avx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case Isa::avx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl");
  }
  return false;
}

const PacketKernels* packet_kernels(Isa isa) {
  if (!cpu_supports(isa)) return nullptr;
  switch (isa) {
    case Isa::sse4: return &sse4::kKernels;
    case Isa::avx2: return &avx2::kKernels;
    case Isa::avx512: return &avx512::kKernels;
    default: return nullptr;
  }
}

Isa best_isa() {
  const Isa widest_first[] = {Isa::avx512, Isa::avx2, Isa::sse4};
  for (Isa isa : widest_first)
    if (cpu_supports(isa)) return isa;
  return Isa::scalar;
}

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::scalar: return "scalar";
    case Isa::sse4: return "sse4";
    case Isa::avx2: return "avx2";
    case Isa::avx512: return "avx512";
  }
  return "unknown";
}

}  // namespace tetcast::simd
