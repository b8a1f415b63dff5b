#include "traversal/walk.hpp"

namespace tetcast {

RayOutcome cast_ray(const PreparedMesh& mesh, const ScreenPoints& screen, double px, double py,
                    std::span<const PixelEntry> entries, const RayParams& params,
                    const RayDepth& depth) {
  return with_ray_mode(params, [&]<class Mode>(Mode) {
    RayIntegrator<Mode> ray(params, depth, screen.cell_s.empty() ? nullptr : &screen.cell_s);
    RayOutcome out = walk_ray(mesh, screen, px, py, entries,
                              [&](const Segment& s) { return ray.screen_segment(s); });
    const RayEnd end = ray.end();
    out.color = end.color;
    out.depth_z = end.depth_z;
    return out;
  });
}

}  // namespace tetcast
