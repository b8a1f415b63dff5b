#include "traversal/packet_walk.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "integration/integrator.hpp"
#include "integration/shading.hpp"
#include "tetcast/error.hpp"
#include "view/view_transform.hpp"

namespace tetcast {


namespace {

constexpr int kSpecialPerUnit = 16, kSpecialIntervals = 12 * kSpecialPerUnit;

// The walk prefetches its next rows only where the tets' links and the
// screen points take more than this. Measured on Zen 5 (32 MB of L3 per
// CCD), one thread, the walk without prefetches against the walk with
// them: 4-13% faster with 6.6-7.6 MB (Blunt Fin, Combustion), 10.5 MB and
// 21 MB of rows, 2% slower with 38 MB, 22-24% slower with 228 MB
// (docs/performance.md, "Prefetches"). Those sizes counted 32 bytes per
// tet (then its points and neighbours), which is again what the walk reads
// per tet (its links).
constexpr size_t kPrefetchAboveBytes = size_t(32) << 20;

// Bounds on what the kernels are given per unit of the float frame, so
// that no product in their integrators overflows float (no inf, so no
// inf - inf or 0 * inf): lengths there are at most a few hundred units (a
// ray across the mesh, at most 1/cos of the widest view angle). The exact
// model's optical depths stay below 1e33; a piece of attenuation 1e30 per
// unit is opaque after 1e-15 of a unit (far below the resolution of float
// depths), just as one of the larger value it stands for, and the colour
// where it becomes so differs by less than 1e-5 for pieces down to 1e-20
// units. The paper's formulas multiply colour (emitted per unit length),
// attenuation and squared length: 1e16 each keeps that below 1e37 (for
// huge attenuations the formulas give a colour far below 0 either way,
// which the compositor clamps).
constexpr double kLargestExactAttenuation = 1e30;
constexpr double kLargestPaperValue = 1e16;

// Cubic Hermite pieces of f on [i/16, (i+1)/16], from the double-precision
// functions and their derivatives (erfcx' = 2x erfcx - 2/sqrt(pi),
// D' = 1 - 2x D): error below about 5e-7 (h^4/384 |f''''|, largest at x = 0).
void append_cubics(double (*f)(double), double (*df)(double, double), std::vector<float> c[4]) {
  const double h = 1.0 / kSpecialPerUnit;
  for (int i = 0; i < kSpecialIntervals; ++i) {
    const double x0 = i * h, x1 = x0 + h, f0 = f(x0), f1 = f(x1);
    const double d0 = h * df(x0, f0), d1 = h * df(x1, f1);
    c[0].push_back(float(f0));
    c[1].push_back(float(d0));
    c[2].push_back(float(3 * (f1 - f0) - 2 * d0 - d1));
    c[3].push_back(float(2 * (f0 - f1) + d0 + d1));
  }
}

}  // namespace

void PacketWalk::set_isosurfaces(const RayParams& params) {
  if (!params.iso) return;
  const IsoSurfaces& iso = *params.iso;
  std::vector<size_t> order(iso.s.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return iso.s[a] < iso.s[b]; });
  for (size_t k : order) {
    const RayColor& c = iso.color[k];
    iso_s_.push_back(float(iso.s[k]));
    for (double v : {c.r, c.g, c.b, c.a}) iso_rgba_.push_back(float(v));
  }
  inputs_.iso_count = int(iso_s_.size());
  inputs_.iso_s = iso_s_.data();
  inputs_.iso_rgba = iso_rgba_.data();
}

PacketWalk::PacketWalk(const PreparedMesh& pm, const ScreenPointsF& sp, const PixelLists& lists,
                       const RayParams& params, const WalkRays& wf) {
  // The kernels' lengths are in the float frame's unit (ScreenArrays::
  // unit world units): attenuation per world unit times it, and so the
  // paper integrator's colour, which is emitted per unit of length. The
  // slopes come from the bounded values, so that the function stays
  // continuous where one was bounded.
  const double inv_unit = params.inv_unit, length_unit = sp.unit;
  // (The other blends read the transfer function's colours as they are.)
  const bool paper = params.integrator == Integrator::paper && params.blend == BlendMode::composite;
  const double largest = paper ? kLargestPaperValue : kLargestExactAttenuation;
  auto kernel_values = [&](const TransferPoint& q, double v[4]) {
    const double rgb[3] = {q.r, q.g, q.b};
    for (int c = 0; c < 3; ++c) v[c] = paper ? std::min(rgb[c] * length_unit, largest) : rgb[c];
    v[3] = std::min(q.a * inv_unit * length_unit, largest);
  };
  const auto& p = params.transfer->points();
  for (const TransferPoint& q : p) lo_.push_back(float(q.s));
  for (size_t k = 0; k + 1 < p.size(); ++k) {
    double f[4], b[4];
    kernel_values(p[k], f);
    kernel_values(p[k + 1], b);
    const double ds = p[k + 1].s - p[k].s;
    for (int c = 0; c < 4; ++c) {
      value_[c].push_back(float(f[c]));
      slope_[c].push_back(ds > 0 ? float((b[c] - f[c]) / ds) : 0.0f);
    }
  }
  double end[4];
  kernel_values(p.back(), end);
  for (int c = 0; c < 4; ++c) {
    value_[c].push_back(float(end[c]));
    slope_[c].push_back(0.0f);
  }
  append_cubics(detail::erfcx, [](double x, double f) { return 2 * x * f - 1.1283791670955126; },
                special_);
  append_cubics(detail::dawson, [](double x, double f) { return 1 - 2 * x * f; }, special_);
  inputs_ = {{sp.x.data(), sp.y.data(), sp.z.data(), sp.s.data(), sp.rows.data()},
             pm.mesh.tets.data(),
             pm.connectivity.links.data(),
             lists.offset.data(),
             lists.entries.data(),
             lists.width,
             {int(lo_.size()), lo_.data(), value_[0].data(), value_[1].data(), value_[2].data(),
              value_[3].data(), slope_[0].data(), slope_[1].data(), slope_[2].data(), slope_[3].data()},
             params.integrator == Integrator::exact,
             {special_[0].data(), special_[1].data(), special_[2].data(), special_[3].data()},
             kSpecialIntervals,
             kSpecialPerUnit,
             float(params.max_alpha),
             uint32_t(pm.mesh.tet_count() + 16),
             sp.cell_s.empty() ? nullptr : sp.cell_s.data()};
  if (wf.frame && wf.frame->perspective) {
    inputs_.perspective = true;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) inputs_.ray_matrix[3 * r + c] = float(wf.frame->ray_matrix[c][r]);
  }
  static_assert(int(BlendMode::maximum) == simd::kBlendMaximum && int(BlendMode::minimum) == simd::kBlendMinimum &&
                int(BlendMode::average) == simd::kBlendAverage && int(BlendMode::isosurface) == simd::kBlendIsosurface);
  inputs_.blend = int(params.blend);
  set_isosurfaces(params);
  // (the attenuation the table holds is per float-frame unit)
  inputs_.unit_distance = float(1 / (inv_unit * length_unit));
  inputs_.z_end = wf.z_end;
  const double z_far = wf.z_far * sp.z_scale;  // in the float frame's Z
  inputs_.z_far = std::isfinite(z_far) ? float(clamp_to_float_screen(z_far)) : float(z_far);
  inputs_.skip = wf.skip;
  if (wf.depth_opacity) inputs_.depth_opacity = float(*wf.depth_opacity);
  const size_t walk_bytes = pm.mesh.tet_count() * 2 * sizeof(uint32_t[4]) + sp.rows.size() * sizeof(float);
  inputs_.prefetch = walk_bytes > kPrefetchAboveBytes;
  if (params.shading) set_light(*params.shading, wf, sp);
}

// With flat normals the light of a ray is constant in each tet: read from
// a row per tet, or made per lane from the tet's normal when the rays have
// many directions (perspective). With smooth normals the lanes
// interpolate the points' gradients, given in the screen form of the
// scalar (times -Z in perspective: linear in the screen).
void PacketWalk::set_light(const ShadingFrame& shading, const WalkRays& wf, const ScreenPointsF& screen) {
  if (!wf.frame) throw Error("packet walk: shading needs the frame's view");
  const ViewFrame& frame = *wf.frame;
  const Shading& s = shading.settings();
  simd::ShadeLight& light = inputs_.shade_light;
  if (s.shade) light = {float(s.ambient), float(s.diffuse), float(s.specular), float(s.specular_power)};
  light.headlight = shading.light_direction() == glm::dvec3(0);
  for (int c = 0; c < 3; ++c) {
    light.to_light[c] = float(shading.light_direction()[c]);
    light.view_to_eye[c] = float(-frame.view[c]);
  }
  if (shading.flat()) {
    if (frame.perspective) {
      shading.tet_normal_rows(shade_rows_);
      inputs_.shade_per_ray = true;
    } else {
      shading.tet_light_rows(frame.view, shade_rows_);
    }
    inputs_.shade_rows = shade_rows_.data();
    return;
  }
  const std::span<const double> g = shading.point_gradients();
  const size_t points = g.size() / 3;
  shade_rows_.assign(4 * points, 0.0f);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, points, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t p = r.begin(); p != r.end(); ++p) {
      const double to_screen = frame.perspective ? -double(screen.z[p]) : 1.0;
      for (int c = 0; c < 3; ++c) shade_rows_[4 * p + c] = float(g[3 * p + c] * to_screen);
    }
  });
  inputs_.point_gradients = shade_rows_.data();
  for (const GradientOpacityPoint& point : s.gradient_opacity) {
    gradient_magnitudes_.push_back(float(point.magnitude));
    gradient_opacities_.push_back(float(point.opacity));
  }
  inputs_.gradient_opacity_points = int(gradient_magnitudes_.size());
  inputs_.gradient_magnitudes = gradient_magnitudes_.data();
  inputs_.gradient_opacities = gradient_opacities_.data();
}

}  // namespace tetcast
