#pragma once
// The rays of the near zone (view/near_zone.hpp), which start at the near
// plane inside the mesh or may meet tets that screen space cannot show. In
// such near tets the walk runs in world space, in double precision: each
// exit is the face plane the ray meets first beyond its current depth.
// Everywhere else it hands over to the screen-space walk (walk.hpp), which
// hands back before entering a near tet. On leaving the mesh the ray
// re-enters at the nearest boundary face ahead of it, from its pixel list
// or from the near zone's own boundary faces.
#include <span>

#include "traversal/walk.hpp"
#include "view/near_zone.hpp"

namespace tetcast {

struct WorldRayInputs {
  const PreparedMesh* mesh;
  const ViewFrame* frame;
  const NearZone* zone;
  const ScreenPoints* screen;  // double screen points of the frame
  ScalarNormalisation scalar;   // the scalar to [0, 255]
  // The pixel lists' depths are screen Z times this (the float frame's
  // lists on the packet path, ScreenArrays::z_scale); so is a hand-over's.
  double list_z_scale = 1;
};

// The ray of pixel (i, j); `entries` is its pixel list (depths in screen
// Z times list_z_scale), `depth` says where it ends. RayOutcome::depth_z
// is in screen Z.
RayOutcome cast_world_ray(const WorldRayInputs& in, int i, int j, std::span<const PixelEntry> entries,
                          const RayParams& params, const RayDepth& depth);

// The start of such a ray, for the packet kernels to go on with: walked
// until the screen-space walk could take over for the rest of the ray.
struct RayStart {
  enum Kind {
    done,      // the whole ray: `outcome` is final
    handover,  // the kernels go on from `entry` (then the pixel list beyond it)
    whole      // the ray meets a cut boundary face later: cast it whole here
  } kind;
  RayOutcome outcome;  // colour and counts so far
  PixelEntry entry{};  // handover: screen Z and face handle
};
RayStart start_world_ray(const WorldRayInputs& in, int i, int j, std::span<const PixelEntry> entries,
                         const RayParams& params, const RayDepth& depth);

}  // namespace tetcast
