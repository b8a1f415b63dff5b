#pragma once
// Ray casting: the walk of one ray through the tets, from each entry in
// its pixel's list, choosing the exit face of every tet by the edge tests
// (simd/edge_function.hpp) and integrating each ray-tet segment.
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "integration/integrator.hpp"
#include "integration/ray_modes.hpp"
#include "view/view_transform.hpp"
#include "visibility/visibility.hpp"

namespace tetcast {

class PreparedMesh;

// What one ray's screen depths mean (view/view_transform.hpp) and where
// it ends.
struct RayDepth {
  bool perspective = false;  // Z = -1/h and the screen scalar is s/h
  double k = 1;              // perspective: world length per unit h
  double z_end = std::numeric_limits<double>::infinity();  // far plane, opaque geometry
  double depth_opacity = 2;  // RayOutcome::depth_z where the opacity reaches it
  RayLine line;  // the ray in world space (the shaded modes' light and normals)
  // The world distance along the ray at screen depth Z (ViewFrame::ray_t).
  double ray_t(double Z) const { return perspective ? -k / Z : Z; }
};

struct RayOutcome {
  RayColor color;          // premultiplied, before the background
  uint64_t samples = 0;    // segments integrated
  bool degenerate = false; // crossed an edge or vertex exactly
  bool fallback = false;   // needed the last-resort exit search
  bool lost = false;       // even that failed: part of the ray is missing
  bool overlapped = false; // entered a part of the mesh inside a stretch already crossed
  double depth_z = std::numeric_limits<double>::infinity();  // see RayDepth
  uint32_t stop_face = 0xFFFFFFFFu;  // see walk_ray with may_enter
  double stop_z = 0;  // where it stopped there, or last left the mesh
};

// A segment of the ray inside one tet, as the walk found it.
struct Segment {
  uint32_t tet;
  double z_front, z_back, s_front, s_back;
};

// Integrates one ray's segments front to back in a ray mode
// (integration/ray_modes.hpp), the walks' visitor: cuts them where the ray
// ends, converts screen terms to world ones for perspective frames
// (view/view_transform.hpp) and takes cell data (the normalised scalar per
// tet; null for point data) from the tet.
template <class Mode>
class RayIntegrator {
 public:
  RayIntegrator(const RayParams& params, const RayDepth& depth, const std::vector<double>* cell_s)
      : params_(params), depth_(depth), cell_s_(cell_s) {}
  // A segment in screen terms; false once the ray is done (opaque or ended).
  bool screen_segment(Segment seg);
  // A segment of tet `tet` already in world terms, its ends in screen Z.
  bool integrate(uint32_t tet, double s_front, double s_back, double length, double z_front, double z_back) {
    RaySegmentTerms seg{s_front, s_back, length, z_front, z_back, depth_.perspective};
    if constexpr (Mode::kShaded) {
      seg.tet = tet;
      seg.t_front = depth_.ray_t(z_front);
      seg.t_back = depth_.ray_t(z_back);
      seg.line = &depth_.line;
    }
    return Mode::add(params_, depth_.depth_opacity, state_, seg);
  }
  // The pixel so far (colour premultiplied; depth: see RayDepth).
  RayEnd end() const { return Mode::end(params_, depth_.depth_opacity, state_); }

 private:
  const RayParams& params_;
  const RayDepth& depth_;
  const std::vector<double>* cell_s_;
  typename Mode::State state_;
};

// A segment in screen terms, as the integrators take it: cut where the ray
// ends, its length in world units and its scalars perspective-correct;
// cell data takes the tet's constant (the homogeneous emission-absorption
// integral within each cell).
template <class Mode>
bool RayIntegrator<Mode>::screen_segment(Segment seg) {
  if (seg.z_front >= depth_.z_end) return false;
  bool last = false;
  if (seg.z_back > depth_.z_end) {
    const double part = (depth_.z_end - seg.z_front) / (seg.z_back - seg.z_front);
    seg.s_back = seg.s_front + part * (seg.s_back - seg.s_front);
    seg.z_back = depth_.z_end;
    last = true;
  }
  double length = seg.z_back - seg.z_front;
  if (depth_.perspective) {
    seg.s_front /= -seg.z_front;
    seg.s_back /= -seg.z_back;
    length = depth_.k * length / (seg.z_front * seg.z_back);
  }
  if (cell_s_) seg.s_front = seg.s_back = (*cell_s_)[seg.tet];
  return integrate(seg.tet, seg.s_front, seg.s_back, length, seg.z_front, seg.z_back) && !last;
}

// One ray, through pixel centre (px, py), entering at `entries` in order.
RayOutcome cast_ray(const PreparedMesh& mesh, const ScreenPoints& screen, double px, double py,
                    std::span<const PixelEntry> entries, const RayParams& params,
                    const RayDepth& depth = {});

// The walk alone, for tests and benchmarks: calls visit(segment) for each
// tet crossed, until visit returns false. Returns degenerate/fallback
// flags in the outcome (colour left empty).
template <class Visit>
RayOutcome walk_ray(const PreparedMesh& mesh, const ScreenPoints& screen, double px, double py,
                    std::span<const PixelEntry> entries, Visit&& visit);

// The same, stopping before entering a tet for which may_enter(tet) is
// false: then RayOutcome::stop_face is the face handle it would have
// entered through and stop_z where. Used by the near zone's walk, which
// takes over in tets that screen space cannot show.
template <class Visit, class MayEnter>
RayOutcome walk_ray(const PreparedMesh& mesh, const ScreenPoints& screen, double px, double py,
                    std::span<const PixelEntry> entries, Visit&& visit, MayEnter&& may_enter);

}  // namespace tetcast

#include "traversal/walk_impl.hpp"
