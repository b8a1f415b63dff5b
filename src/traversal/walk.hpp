#pragma once
// Ray casting: the walk of one ray through the tets, from each entry in
// its pixel's list, choosing the exit face of every tet by the edge tests
// (simd/edge_function.hpp) and integrating each ray-tet segment.
#include <cstdint>
#include <limits>
#include <span>

#include "integration/integrator.hpp"
#include "tetcast/render.hpp"
#include "view/view_transform.hpp"
#include "visibility/visibility.hpp"

namespace tetcast {

class PreparedMesh;

struct RayParams {
  const TransferFunction* transfer = nullptr;
  Integrator integrator = Integrator::exact;
  double inv_unit = 1;     // 1 / unit distance
  double max_alpha = 0.995;
};

// What one ray's screen depths mean (view/view_transform.hpp) and where
// it ends.
struct RayDepth {
  bool perspective = false;  // Z = -1/h and the screen scalar is s/h
  double k = 1;              // perspective: world length per unit h
  double z_end = std::numeric_limits<double>::infinity();  // far plane, opaque geometry
  double depth_opacity = 2;  // RayOutcome::depth_z where the opacity reaches it
};

struct RayOutcome {
  RayColor color;          // premultiplied, before the background
  uint64_t samples = 0;    // segments integrated
  bool degenerate = false; // crossed an edge or vertex exactly
  bool fallback = false;   // needed the last-resort exit search
  bool lost = false;       // even that failed: part of the ray is missing
  double depth_z = std::numeric_limits<double>::infinity();  // see RayDepth
};

// One ray, through pixel centre (px, py), entering at `entries` in order.
RayOutcome cast_ray(const PreparedMesh& mesh, const ScreenPoints& screen, double px, double py,
                    std::span<const PixelEntry> entries, const RayParams& params,
                    const RayDepth& depth = {});

// A segment of the ray inside one tet, as the walk found it.
struct Segment {
  uint32_t tet;
  double z_front, z_back, s_front, s_back;
};

// The walk alone, for tests and benchmarks: calls visit(segment) for each
// tet crossed, until visit returns false. Returns degenerate/fallback
// flags in the outcome (colour left empty).
template <class Visit>
RayOutcome walk_ray(const PreparedMesh& mesh, const ScreenPoints& screen, double px, double py,
                    std::span<const PixelEntry> entries, Visit&& visit);

}  // namespace tetcast

#include "traversal/walk_impl.hpp"
