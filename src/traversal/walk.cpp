#include "traversal/walk.hpp"

namespace tetcast {

namespace {

// Where a segment's scalars come from: the point field interpolated by the
// walk, or the constant of the tet's cell (cell data rendered exactly, the
// homogeneous emission-absorption integral within each cell).
struct PointScalars {
  void operator()(Segment&) const {}
};
struct CellScalars {
  const std::vector<double>& cell_s;
  void operator()(Segment& seg) const { seg.s_front = seg.s_back = cell_s[seg.tet]; }
};

template <class Scalars>
RayOutcome cast_ray_with(const PreparedMesh& mesh, const ScreenPoints& screen, double px, double py,
                         std::span<const PixelEntry> entries, const RayParams& params,
                         const Scalars& scalars) {
  RayColor color;
  const TransferFunction& tf = *params.transfer;
  auto integrate = [&](Segment seg) {
    scalars(seg);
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

}  // namespace

RayOutcome cast_ray(const PreparedMesh& mesh, const ScreenPoints& screen, double px, double py,
                    std::span<const PixelEntry> entries, const RayParams& params) {
  if (!screen.cell_s.empty())
    return cast_ray_with(mesh, screen, px, py, entries, params, CellScalars{screen.cell_s});
  return cast_ray_with(mesh, screen, px, py, entries, params, PointScalars{});
}

}  // namespace tetcast
