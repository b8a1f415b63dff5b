#pragma once
// The near zone: where the near plane cuts into the mesh (a camera close
// to the data or inside it). Rays then start at the near plane, inside the
// tet that holds their start point, and tets reaching in front of the near
// plane (for perspective cameras possibly behind the eye, where screen
// space has no image) cannot be walked in screen space. Every pixel whose
// ray may meet such a tet beyond the near plane is cast on the world-space
// walk instead (traversal/world_walk.hpp); the screen-space stages never
// see those tets' boundary faces. Built per frame, only when some point
// lies in front of the near plane.
#include <algorithm>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "view/view_transform.hpp"

namespace tetcast {

class PreparedMesh;

inline constexpr uint32_t kNoTet = 0xFFFFFFFFu;

struct NearZone {
  std::vector<uint8_t> before_near;  // per point: in front of the near plane
  std::vector<uint8_t> pixel;        // per pixel: cast on the world-space walk
  std::vector<uint32_t> start_tet;   // per pixel: the tet holding the ray's start, or kNoTet
  // Further tets holding a ray's start (parts overlapping at the near
  // plane, or a start on a face shared by two tets), sorted by pixel:
  // (pixel, tet) pairs, rare, so not a per-pixel array.
  std::vector<std::pair<uint32_t, uint32_t>> more_starts;
  // Boundary faces cut by the near plane (left out of the pixel lists):
  // the near zone's walk tests them itself, within their screen boxes
  // (4 per face: x0, x1, y0, y1, of the part beyond the plane).
  std::vector<uint32_t> boundary_faces;
  std::vector<double> boundary_boxes;
  uint64_t crossing_tets = 0;

  bool active() const { return !before_near.empty(); }
  // A tet with a point in front of the near plane: screen space may not show it.
  bool near_tet(const uint32_t* v) const {
    return before_near[v[0]] | before_near[v[1]] | before_near[v[2]] | before_near[v[3]];
  }
  // The tets of more_starts for pixel p.
  std::span<const std::pair<uint32_t, uint32_t>> more_starts_of(size_t p) const {
    auto lo = std::lower_bound(more_starts.begin(), more_starts.end(), std::pair<uint32_t, uint32_t>(uint32_t(p), 0));
    auto hi = lo;
    while (hi != more_starts.end() && hi->first == p) ++hi;
    return {lo, hi};
  }
  uint64_t bytes() const {
    return before_near.capacity() + pixel.capacity() + 4 * (start_tet.capacity() + boundary_faces.capacity()) +
           8 * (boundary_boxes.capacity() + more_starts.capacity());
  }
};

NearZone build_near_zone(const PreparedMesh& mesh, const ViewFrame& frame);

}  // namespace tetcast
