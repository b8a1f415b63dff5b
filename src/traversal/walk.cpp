#include "traversal/walk.hpp"

#include <algorithm>
#include <limits>

namespace tetcast {

// A segment in screen terms, as the integrators take it: cut where the ray
// ends, its length in world units and its scalars perspective-correct;
// cell data takes the tet's constant (the homogeneous emission-absorption
// integral within each cell).
bool RayIntegrator::screen_segment(Segment seg) {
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
  return integrate(seg.s_front, seg.s_back, length, seg.z_back) && !last;
}

bool RayIntegrator::integrate(double s_front, double s_back, double length, double z_back) {
  const TransferFunction& tf = *params_.transfer;
  if (params_.integrator == Integrator::paper) {
    ColorAttenuation f = tf.at(s_front), b = tf.at(s_back);
    f.a *= params_.inv_unit;
    b.a *= params_.inv_unit;
    integrate_paper(f, b, length, color);
  } else {
    integrate_exact(tf, s_front, s_back, length, params_.inv_unit, color);
  }
  if (color.a >= depth_.depth_opacity && depth_z == std::numeric_limits<double>::infinity())
    depth_z = z_back;
  return color.a < params_.max_alpha;
}

RayOutcome cast_ray(const PreparedMesh& mesh, const ScreenPoints& screen, double px, double py,
                    std::span<const PixelEntry> entries, const RayParams& params,
                    const RayDepth& depth) {
  RayIntegrator ray(params, depth, screen.cell_s.empty() ? nullptr : &screen.cell_s);
  RayOutcome out = walk_ray(mesh, screen, px, py, entries, [&](const Segment& s) { return ray.screen_segment(s); });
  out.color = ray.color;
  out.depth_z = ray.depth_z;
  return out;
}

}  // namespace tetcast
