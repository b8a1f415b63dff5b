#include "traversal/walk.hpp"

namespace tetcast {

RayOutcome cast_ray(const PreparedMesh& mesh, const ScreenPoints& screen, double px, double py,
                    std::span<const PixelEntry> entries, const RayParams& params) {
  RayColor color;
  const TransferFunction& tf = *params.transfer;
  auto integrate = [&](const Segment& seg) {
    double length = seg.z_back - seg.z_front;
    if (params.integrator == Integrator::paper) {
      ColorAttenuation f = tf.at(seg.s_front), b = tf.at(seg.s_back);
      f.a *= params.inv_unit;
      b.a *= params.inv_unit;
      integrate_paper(f, b, length, color);
    } else {
      integrate_exact(tf, seg.s_front, seg.s_back, length, params.inv_unit, color);
    }
    return color.a < params.max_alpha;
  };
  RayOutcome out = walk_ray(mesh, screen, px, py, entries, integrate);
  out.color = color;
  return out;
}

}  // namespace tetcast
