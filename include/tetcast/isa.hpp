#pragma once
// The instruction sets of the packet kernels (the list: tetcast/isa_table.def).
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tetcast {

// `automatic` takes the widest this CPU has; `scalar` is the
// double-precision reference path, one ray at a time; the rest are the
// packet kernels of the table (sse4, avx2, avx512 on x86-64, neon on arm64).
enum class Isa {
  automatic,
  scalar,
#define TETCAST_ISA(name, lanes, architecture, flags, check) name,
#include "tetcast/isa_table.def"
#undef TETCAST_ISA
};

// "auto", "scalar" or the table's name.
constexpr const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::automatic: return "auto";
    case Isa::scalar: return "scalar";
#define TETCAST_ISA(name, lanes, architecture, flags, check) \
  case Isa::name: return #name;
#include "tetcast/isa_table.def"
#undef TETCAST_ISA
  }
  return "unknown";
}

// Rays per packet: 1 for scalar, 0 for automatic (not known before the CPU is).
constexpr int isa_lanes(Isa isa) {
  switch (isa) {
    case Isa::automatic: return 0;
    case Isa::scalar: return 1;
#define TETCAST_ISA(name, lanes, architecture, flags, check) \
  case Isa::name: return lanes;
#include "tetcast/isa_table.def"
#undef TETCAST_ISA
  }
  return 0;
}

// Every name isa_from_name() takes: auto, scalar, then the table's.
std::vector<std::string> isa_names();
// The Isa of a name, or nothing when it is none of isa_names().
std::optional<Isa> isa_from_name(std::string_view name);
// The packet kernels of the table, whether or not this build or CPU has them.
std::vector<Isa> packet_isas();

bool isa_supported(Isa isa);  // by this build and CPU (automatic and scalar always are)
Isa best_isa();               // what automatic resolves to

}  // namespace tetcast
