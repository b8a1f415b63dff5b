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
#include <cstdint>
#include <vector>

#include "view/view_transform.hpp"

namespace tetcast {

class PreparedMesh;

inline constexpr uint32_t kNoTet = 0xFFFFFFFFu;

struct NearZone {
  std::vector<uint8_t> before_near;  // per point: in front of the near plane
  std::vector<uint8_t> pixel;        // per pixel: cast on the world-space walk
  std::vector<uint32_t> start_tet;   // per pixel: the tet holding the ray's start, or kNoTet
  // Boundary faces with a point in front of the near plane (left out of
  // the pixel lists): the world-space walk tests them itself.
  std::vector<uint32_t> boundary_faces;
  uint64_t crossing_tets = 0;

  bool active() const { return !before_near.empty(); }
  uint64_t bytes() const {
    return before_near.capacity() + pixel.capacity() + 4 * (start_tet.capacity() + boundary_faces.capacity());
  }
};

NearZone build_near_zone(const PreparedMesh& mesh, const ViewFrame& frame);

}  // namespace tetcast
