#pragma once
// `tetcast verify`: checks tetcast on a user's own mesh against the two
// independent references the tests use. For a set of views (the six axis
// views, the eight diagonals and random ones, at even and odd image sizes)
// every pixel's list of boundary entries is compared with Embree's
// front-facing hits on the same boundary triangles, and a sample of pixels
// of the rendered image with the double-precision brute force.
#include <cstdint>
#include <string>
#include <vector>

#include "tetcast/render.hpp"

namespace tetcast {
class PreparedMesh;
}

namespace tetcast::verify {

struct VisibilityTally {
  uint64_t pixels = 0, active = 0;
  uint64_t ambiguous = 0;   // a triangle edge within Embree's float rounding: not judged
  uint64_t entries = 0;     // list entries compared
  uint64_t mismatches = 0;
  double max_depth_error = 0;
  std::vector<std::string> examples;  // the first few mismatches, described
  void fail(const std::string& what);
};

// Pixel lists of one view against Embree.
VisibilityTally compare_visibility(const PreparedMesh& mesh, const Camera& camera);

struct SampleTally {
  uint64_t sampled = 0, mismatches = 0;
  double max_difference = 0;  // largest channel difference
};

// `samples` pixels of `image` (rendered with `options`), chosen at random
// among those the volume covers, against the brute force.
SampleTally compare_samples(const PreparedMesh& mesh, const RenderOptions& options, const Image& image,
                            int samples, uint64_t seed, double tolerance);

struct VerifyOptions {
  int random_views = 8;
  int samples = 64;    // brute-force pixels per view
  uint64_t seed = 1;
  Isa isa = Isa::automatic;
};

struct ViewReport {
  std::string name;
  Camera camera;
  VisibilityTally visibility;
  SampleTally samples;
  RenderStats stats;
};

std::vector<ViewReport> verify_views(const PreparedMesh& mesh, const VerifyOptions& options);
bool all_agree(const std::vector<ViewReport>& reports);
// One row per view and a total: pixels, mismatches, largest differences,
// degenerate, fallback, redone and lost rays.
std::string format_table(const std::vector<ViewReport>& reports);

}  // namespace tetcast::verify
