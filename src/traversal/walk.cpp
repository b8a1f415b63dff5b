#include "traversal/walk.hpp"

#include <algorithm>
#include <limits>

namespace tetcast {

namespace {

// Where a segment's scalars come from: the point field interpolated by the
// walk, or the constant of the tet's cell (cell data rendered exactly, the
// homogeneous emission-absorption integral within each cell).
struct PointScalars {
  static constexpr bool kPerCell = false;
  void operator()(Segment&) const {}
};
struct CellScalars {
  static constexpr bool kPerCell = true;
  const std::vector<double>& cell_s;
  void operator()(Segment& seg) const { seg.s_front = seg.s_back = cell_s[seg.tet]; }
};

// A segment in screen terms, as the integrators take it: cut where the ray
// ends, its length in world units and its scalars perspective-correct.
// Returns false when the ray ended before the segment.
bool to_world(Segment& seg, const RayDepth& d, bool per_cell, bool& last) {
  if (seg.z_front >= d.z_end) return false;
  if (seg.z_back > d.z_end) {
    const double part = (d.z_end - seg.z_front) / (seg.z_back - seg.z_front);
    seg.s_back = seg.s_front + part * (seg.s_back - seg.s_front);
    seg.z_back = d.z_end;
    last = true;
  }
  if (d.perspective) {
    if (!per_cell) {
      seg.s_front /= -seg.z_front;
      seg.s_back /= -seg.z_back;
    }
    seg.z_back = seg.z_front + d.k * (seg.z_back - seg.z_front) / (seg.z_front * seg.z_back);
  }
  return true;
}

template <class Scalars>
RayOutcome cast_ray_with(const PreparedMesh& mesh, const ScreenPoints& screen, double px, double py,
                         std::span<const PixelEntry> entries, const RayParams& params,
                         const RayDepth& depth, const Scalars& scalars) {
  RayColor color;
  const TransferFunction& tf = *params.transfer;
  double depth_z = std::numeric_limits<double>::infinity();
  auto integrate = [&](Segment seg) {
    const double z_exit = std::min(seg.z_back, depth.z_end);
    bool last = false;
    if (!to_world(seg, depth, Scalars::kPerCell, last)) return false;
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
    if (color.a >= depth.depth_opacity && depth_z == std::numeric_limits<double>::infinity())
      depth_z = z_exit;
    return !last && color.a < params.max_alpha;
  };
  RayOutcome out = walk_ray(mesh, screen, px, py, entries, integrate);
  out.color = color;
  out.depth_z = depth_z;
  return out;
}

}  // namespace

RayOutcome cast_ray(const PreparedMesh& mesh, const ScreenPoints& screen, double px, double py,
                    std::span<const PixelEntry> entries, const RayParams& params,
                    const RayDepth& depth) {
  if (!screen.cell_s.empty())
    return cast_ray_with(mesh, screen, px, py, entries, params, depth, CellScalars{screen.cell_s});
  return cast_ray_with(mesh, screen, px, py, entries, params, depth, PointScalars{});
}

}  // namespace tetcast
