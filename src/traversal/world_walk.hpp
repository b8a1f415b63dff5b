#pragma once
// The walk of one ray in world space, in double precision: for the rays of
// the near zone (view/near_zone.hpp), which start at the near plane inside
// the mesh or may meet tets that screen space cannot show. Each tet's exit
// is the face plane the ray meets first beyond its current depth; on
// leaving the mesh the ray re-enters at the nearest boundary face ahead of
// it, from its pixel list or from the near zone's own boundary faces.
#include <span>

#include "traversal/walk.hpp"
#include "view/near_zone.hpp"

namespace tetcast {

struct WorldRayInputs {
  const PreparedMesh* mesh;
  const ViewFrame* frame;
  const NearZone* zone;
  double scalar_lo = 0, scalar_scale = 0;  // normalised s = (s - lo) * scale
};

// The ray of pixel (i, j); `entries` is its pixel list (depths in screen
// Z), `depth` says where it ends. RayOutcome::depth_z is in screen Z too.
RayOutcome cast_world_ray(const WorldRayInputs& in, int i, int j, std::span<const PixelEntry> entries,
                          const RayParams& params, const RayDepth& depth);

}  // namespace tetcast
