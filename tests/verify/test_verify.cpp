// `tetcast verify`'s checks: a sound mesh agrees with both references in
// every view; a corrupted one is caught.
#include <gtest/gtest.h>

#include "connectivity/connectivity.hpp"
#include "reference/meshes.hpp"
#include "scene/prepared_mesh.hpp"
#include "verify/verify.hpp"

namespace tetcast {
namespace {

TEST(Verify, SoundMeshAgreesInEveryView) {
  auto pm = prepare(test::cavity_grid());
  verify::VerifyOptions o;
  o.random_views = 3;
  o.samples = 32;
  const auto reports = verify::verify_views(*pm, o);
  EXPECT_EQ(reports.size(), 6u + 8u + 3u);
  EXPECT_TRUE(verify::all_agree(reports)) << verify::format_table(reports);
  uint64_t sampled = 0;
  for (const auto& r : reports) sampled += r.samples.sampled;
  EXPECT_GT(sampled, 17u * 16u);
}

TEST(Verify, CatchesAWrongNeighbourTable) {
  auto pm = std::const_pointer_cast<PreparedMesh>(prepare(test::jittered_grid()));
  // Interior faces turned into boundary: rays stop early, the brute force does not.
  for (uint32_t h = 0; h < pm->connectivity.handles(); h += 7) pm->connectivity.neighbor(h) = kNoNeighbor;
  verify::VerifyOptions o;
  o.random_views = 1;
  const auto reports = verify::verify_views(*pm, o);
  EXPECT_FALSE(verify::all_agree(reports));
  EXPECT_NE(verify::format_table(reports).find("MISMATCHES"), std::string::npos);
}

}  // namespace
}  // namespace tetcast
