// The instruction-set table (tetcast/isa_table.def) and what is made from
// it: names, lanes, parsing, the CPU checks and the kernels' own records.
#include <gtest/gtest.h>

#include <set>

#include "simd/packet_kernels.hpp"
#include "tetcast/isa.hpp"

namespace tetcast {
namespace {

TEST(IsaTable, NamesRoundTripAndAreUnique) {
  const std::vector<std::string> names = isa_names();
  ASSERT_EQ(names.size(), packet_isas().size() + 2);
  EXPECT_EQ(names[0], "auto");
  EXPECT_EQ(names[1], "scalar");
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), names.size());
  for (const std::string& name : names) {
    const std::optional<Isa> isa = isa_from_name(name);
    ASSERT_TRUE(isa) << name;
    EXPECT_EQ(isa_name(*isa), name);
  }
  for (const char* bad : {"", "AVX2", "avx", "mmx", "auto ", "sse4.2"}) EXPECT_FALSE(isa_from_name(bad)) << bad;
}

TEST(IsaTable, TheKnownEntries) {
  // The widths the kernels were written and measured for.
  const std::pair<const char*, int> known[] = {{"sse4", 4}, {"avx2", 8}, {"avx512", 16}, {"neon", 4}};
  for (const auto& [name, lanes] : known) {
    const std::optional<Isa> isa = isa_from_name(name);
    ASSERT_TRUE(isa) << name;
    EXPECT_EQ(isa_lanes(*isa), lanes) << name;
  }
  EXPECT_EQ(isa_lanes(Isa::scalar), 1);
}

// Every supported instruction set has kernels that say they are its own,
// with the table's width; an unsupported one (another architecture's, or
// one this CPU lacks) has none.
TEST(IsaTable, KernelsMatchTheTableAndTheCpu) {
  int supported = 0;
  for (Isa isa : packet_isas()) {
    const simd::PacketKernels* k = simd::packet_kernels(isa);
    ASSERT_EQ(k != nullptr, isa_supported(isa)) << isa_name(isa);
    if (!k) continue;
    ++supported;
    EXPECT_EQ(k->isa, isa);
    EXPECT_EQ(k->lanes, isa_lanes(isa));
    EXPECT_STREQ(k->name, isa_name(isa));
  }
  EXPECT_EQ(simd::packet_kernels(Isa::scalar), nullptr);
  EXPECT_EQ(simd::packet_kernels(Isa::automatic), nullptr);
  EXPECT_TRUE(isa_supported(Isa::automatic));
  EXPECT_TRUE(isa_supported(Isa::scalar));
  // Each architecture's baseline: x86-64 CPUs of the last fifteen years have
  // SSE4.2 (the project's minimum), every arm64 one NEON.
#if defined(__x86_64__)
  EXPECT_TRUE(isa_supported(Isa::sse4));
  EXPECT_FALSE(isa_supported(Isa::neon));
#elif defined(__aarch64__)
  EXPECT_TRUE(isa_supported(Isa::neon));
  EXPECT_FALSE(isa_supported(Isa::sse4));
  EXPECT_FALSE(isa_supported(Isa::avx512));
#endif
  EXPECT_GT(supported, 0);
  // auto is the widest supported, the last of its architecture's entries.
  const Isa best = best_isa();
  ASSERT_NE(simd::packet_kernels(best), nullptr);
  for (Isa isa : packet_isas())
    if (isa_supported(isa)) EXPECT_LE(isa_lanes(isa), isa_lanes(best)) << isa_name(isa);
}

}  // namespace
}  // namespace tetcast
