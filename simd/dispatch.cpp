// Run-time choice of the packet kernels from the CPU's features, and the
// instruction sets' names: all from the table, tetcast/isa_table.def.
#include "simd/packet_kernels.hpp"

// TETCAST_ON_<architecture>(x): x when the library is built for that
// architecture (CMakeLists.txt compiles the kernels of that architecture's
// entries only), else nothing.
#if defined(__x86_64__)
#define TETCAST_ON_x86_64(...) __VA_ARGS__
#define TETCAST_ON_aarch64(...)
#elif defined(__aarch64__)
#define TETCAST_ON_x86_64(...)
#define TETCAST_ON_aarch64(...) __VA_ARGS__
#else
#define TETCAST_ON_x86_64(...)
#define TETCAST_ON_aarch64(...)
#endif

// The table's CPU checks (see isa_table.def).
#define X86(feature) __builtin_cpu_supports(feature)
#define BASELINE true

namespace tetcast {

namespace simd {
#define TETCAST_ISA(name, lanes, architecture, flags, check) \
  TETCAST_ON_##architecture(namespace name { extern const PacketKernels kKernels; })
#include "tetcast/isa_table.def"
#undef TETCAST_ISA

const PacketKernels* packet_kernels(Isa isa) {
  if (!isa_supported(isa)) return nullptr;
  switch (isa) {
#define TETCAST_ISA(name, lanes, architecture, flags, check) \
  TETCAST_ON_##architecture(case Isa::name: return &name::kKernels;)
#include "tetcast/isa_table.def"
#undef TETCAST_ISA
    default: return nullptr;
  }
}
}  // namespace simd

bool isa_supported(Isa isa) {
#if defined(__x86_64__)
  // The init makes __builtin_cpu_supports safe to call from a static
  // initialiser too.
  __builtin_cpu_init();
#endif
  switch (isa) {
    case Isa::automatic:
    case Isa::scalar: return true;
#define TETCAST_ISA(name, lanes, architecture, flags, check) \
  case Isa::name: return false TETCAST_ON_##architecture(|| (check));
#include "tetcast/isa_table.def"
#undef TETCAST_ISA
  }
  return false;
}

Isa best_isa() {
  Isa best = Isa::scalar;
  for (Isa isa : packet_isas())  // narrowest first within an architecture
    if (isa_supported(isa)) best = isa;
  return best;
}

std::vector<Isa> packet_isas() {
  return {
#define TETCAST_ISA(name, lanes, architecture, flags, check) Isa::name,
#include "tetcast/isa_table.def"
#undef TETCAST_ISA
  };
}

std::vector<std::string> isa_names() {
  std::vector<std::string> names = {isa_name(Isa::automatic), isa_name(Isa::scalar)};
  for (Isa isa : packet_isas()) names.push_back(isa_name(isa));
  return names;
}

std::optional<Isa> isa_from_name(std::string_view name) {
  for (Isa isa : {Isa::automatic, Isa::scalar})
    if (name == isa_name(isa)) return isa;
  for (Isa isa : packet_isas())
    if (name == isa_name(isa)) return isa;
  return std::nullopt;
}

}  // namespace tetcast
