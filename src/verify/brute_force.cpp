#include "verify/brute_force.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <glm/geometric.hpp>
#include <tbb/parallel_for.h>

#include "integration/integrator.hpp"
#include "scene/prepared_mesh.hpp"
#include "tetcast/error.hpp"

namespace tetcast::verify {
namespace {

// Rays within this distance (in pixels, relative to the size of the scene
// in pixels) of a tet count as inside it: far above the rounding of the
// plane tests (~1e-16 relative), and small because it also moves the
// depth where a ray crosses a grazing boundary face (by tolerance / cos).
constexpr double kInclusion = 1e-12;

struct Vec {
  double x, y, z;
};
Vec sub(Vec a, Vec b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec cross(Vec a, Vec b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double dot(Vec a, Vec b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

// The normal of face f (the one opposite v[f]), from its vertices in
// ascending global order so the two tets sharing the face get the same
// numbers; `base` is its lowest vertex. Not oriented.
template <class Point>
Vec face_normal(Point&& point, const uint32_t* v, int f, uint32_t& base) {
  uint32_t w[3], k = 0;
  for (int i = 0; i < 4; ++i)
    if (i != f) w[k++] = v[i];
  std::sort(w, w + 3);
  base = w[0];
  const Vec a = point(w[0]);
  return cross(sub(point(w[1]), a), sub(point(w[2]), a));
}

// The gradient of the field s (at the tet's points v) that is linear over
// the tet p0..p3, by Cramer's rule: rows e_k = p_k - p_0.
void linear_gradient(Vec p0, Vec p1, Vec p2, Vec p3, const std::vector<double>& s, const uint32_t* v,
                     double grad[3]) {
  const Vec e1 = sub(p1, p0), e2 = sub(p2, p0), e3 = sub(p3, p0);
  const Vec c23 = cross(e2, e3), c31 = cross(e3, e1), c12 = cross(e1, e2);
  const double det = dot(e1, c23);
  const double d1 = s[v[1]] - s[v[0]], d2 = s[v[2]] - s[v[0]], d3 = s[v[3]] - s[v[0]];
  grad[0] = (d1 * c23.x + d2 * c31.x + d3 * c12.x) / det;
  grad[1] = (d1 * c23.y + d2 * c31.y + d3 * c12.y) / det;
  grad[2] = (d1 * c23.z + d2 * c31.z + d3 * c12.z) / det;
}

}  // namespace

BruteForce::BruteForce(const PreparedMesh& pm, const ViewFrame& f, double lo, double hi)
    : frame_(f), lo_(lo), hi_(hi) {
  const TetMesh& m = pm.mesh;
  const size_t n = m.point_count();
  world_ = f.perspective || std::isfinite(f.near_z);
  if (world_) {
    s_.resize(n);
    const ScalarNormalisation normalise(lo, hi);
    for (size_t p = 0; p < n; ++p) s_[p] = normalise(pm.point_scalars()[p]);
    const Bounds& b = pm.bounds;
    const double size = std::hypot(b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]);
    world_tets_.reserve(m.tet_count());
    for (size_t t = 0; t < m.tet_count(); ++t) {
      WorldTet tet = make_world_tet(pm, &m.tets[4 * t], kInclusion * (size > 0 ? size : 1));
      if (!pm.cell_scalars().empty()) {
        tet.s0 = normalise(pm.cell_scalars()[t]);
        tet.grad[0] = tet.grad[1] = tet.grad[2] = 0;
      }
      world_tets_.push_back(tet);
    }
    return;
  }
  x_.resize(n);
  y_.resize(n);
  z_.resize(n);
  s_.resize(n);
  pixel_size_ = f.pixel_size;
  const ScalarNormalisation normalise(lo, hi);
  for (size_t p = 0; p < n; ++p) {
    glm::dvec3 d(m.x[p] - f.centre.x, m.y[p] - f.centre.y, m.z[p] - f.centre.z);
    x_[p] = glm::dot(d, f.right) / f.pixel_size + 0.5 * f.width;
    y_[p] = 0.5 * f.height - glm::dot(d, f.up) / f.pixel_size;
    z_[p] = glm::dot(d, f.view) / f.pixel_size;
    s_[p] = normalise(pm.point_scalars()[p]);
  }
  double depth = 0;
  if (n) {
    auto [zl, zh] = std::minmax_element(z_.begin(), z_.end());
    depth = *zh - *zl;
  }
  tolerance_ = kInclusion * (f.width + f.height + depth);
  tets_.reserve(m.tet_count());
  for (size_t t = 0; t < m.tet_count(); ++t) {
    Tet tet = make_tet(&m.tets[4 * t]);
    // Cell data: the scalar is the tet's constant, with no gradient.
    if (!pm.cell_scalars().empty()) {
      tet.base = normalise(pm.cell_scalars()[t]);
      tet.grad[0] = tet.grad[1] = tet.grad[2] = 0;
    }
    tets_.push_back(tet);
  }
}

BruteForce::Tet BruteForce::make_tet(const uint32_t* v) const {
  auto point = [&](uint32_t i) { return Vec{x_[i], y_[i], z_[i]}; };
  Tet t;
  t.xmin = t.ymin = std::numeric_limits<double>::infinity();
  t.xmax = t.ymax = -t.xmin;
  for (int k = 0; k < 4; ++k) {
    t.xmin = std::min(t.xmin, x_[v[k]] - tolerance_);
    t.xmax = std::max(t.xmax, x_[v[k]] + tolerance_);
    t.ymin = std::min(t.ymin, y_[v[k]] - tolerance_);
    t.ymax = std::max(t.ymax, y_[v[k]] + tolerance_);
  }
  for (int f = 0; f < 4; ++f) {
    uint32_t base;
    Vec nrm = face_normal(point, v, f, base);
    Vec a = point(base);
    // Outward: away from the vertex opposite the face (the tet's own
    // orientation is not trusted here).
    double opposite = dot(nrm, sub(point(v[f]), a));
    double slack = tolerance_ * std::sqrt(dot(nrm, nrm));
    t.face[f] = {nrm.x, nrm.y, nrm.z, slack, base, opposite > 0 ? -1.0 : 1.0};
  }
  linear_gradient(point(v[0]), point(v[1]), point(v[2]), point(v[3]), s_, v, t.grad);
  t.v0 = v[0];
  t.base = s_[v[0]];
  return t;
}

// The ray is inside the tet (grown by the tolerance) where it is on the
// inner side of all four face planes: n_out . (p - base) <= slack. A plane
// not parallel to the ray bounds z from below (front face) or above (back
// face); a parallel one keeps or excludes the whole ray. The tolerance is
// what keeps rays that run along a shared face or edge from being lost to
// rounding: every tet around them takes the ray, and the overlap is
// resolved in segments().
bool BruteForce::clip(const Tet& t, double px, double py, double& z_in, double& z_out) const {
  double lo = -std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Plane& p : t.face) {
    double c = p.outward * (p.nx * (px - x_[p.base]) + p.ny * (py - y_[p.base]));
    double nz = p.outward * p.nz;
    if (nz == 0) {
      if (c > p.slack) return false;
      continue;
    }
    double z = z_[p.base] + (p.slack - c) / nz;
    if (nz < 0)
      lo = std::max(lo, z);
    else
      hi = std::min(hi, z);
  }
  z_in = lo;
  z_out = hi;
  return lo < hi && std::isfinite(lo) && std::isfinite(hi);
}

double BruteForce::scalar_at(const Tet& t, double px, double py, double z) const {
  return t.base + t.grad[0] * (px - x_[t.v0]) + t.grad[1] * (py - y_[t.v0]) +
         t.grad[2] * (z - z_[t.v0]);
}

// Tets overlap only by the tolerance, or wholly where the ray runs in a
// shared face or edge; the scalar is continuous there, so any covering tet
// gives the same field. A sweep in depth order keeps each stretch of the
// ray once, from the first tet that covers it.
BruteForce::WorldTet BruteForce::make_world_tet(const PreparedMesh& pm, const uint32_t* v,
                                                double tolerance) const {
  const TetMesh& m = pm.mesh;
  auto point = [&](uint32_t i) { return Vec{m.x[i], m.y[i], m.z[i]}; };
  WorldTet t;
  t.xmin = t.ymin = std::numeric_limits<double>::infinity();
  t.xmax = t.ymax = -t.xmin;
  bool seen = true;
  for (int k = 0; k < 4; ++k) {
    const glm::dvec3 q = frame_.project({m.x[v[k]], m.y[v[k]], m.z[v[k]]});
    if (!(std::isfinite(q.x) && std::isfinite(q.y))) seen = false;
    t.xmin = std::min(t.xmin, q.x);
    t.xmax = std::max(t.xmax, q.x);
    t.ymin = std::min(t.ymin, q.y);
    t.ymax = std::max(t.ymax, q.y);
  }
  // The screen box is only a filter: a hair wider than rounding, and
  // everything for a tet reaching behind the eye.
  const double hair = 1e-6 * (1 + std::abs(t.xmin) + std::abs(t.xmax) + std::abs(t.ymin) + std::abs(t.ymax));
  if (seen) {
    t.xmin -= hair;
    t.ymin -= hair;
    t.xmax += hair;
    t.ymax += hair;
  } else {
    t.xmin = t.ymin = -std::numeric_limits<double>::infinity();
    t.xmax = t.ymax = std::numeric_limits<double>::infinity();
  }
  for (int f = 0; f < 4; ++f) {
    uint32_t base;
    Vec nrm = face_normal(point, v, f, base);
    const Vec a = point(base);
    if (dot(nrm, sub(point(v[f]), a)) > 0) nrm = {-nrm.x, -nrm.y, -nrm.z};
    t.normal[f][0] = nrm.x;
    t.normal[f][1] = nrm.y;
    t.normal[f][2] = nrm.z;
    t.base[f][0] = a.x;
    t.base[f][1] = a.y;
    t.base[f][2] = a.z;
    t.slack[f] = tolerance * std::sqrt(dot(nrm, nrm));
  }
  const Vec p0 = point(v[0]);
  linear_gradient(p0, point(v[1]), point(v[2]), point(v[3]), s_, v, t.grad);
  t.p0[0] = p0.x;
  t.p0[1] = p0.y;
  t.p0[2] = p0.z;
  t.s0 = s_[v[0]];
  return t;
}

// As segments(), along the world ray origin + t direction, within the
// near and far planes.
std::vector<RaySegment> BruteForce::world_segments(double px, double py) const {
  const WorldRay ray = frame_.ray(px, py);
  const Vec o{ray.origin.x, ray.origin.y, ray.origin.z}, d{ray.direction.x, ray.direction.y, ray.direction.z};
  const double t_near = frame_.ray_t(px, py, frame_.near_z);
  const double t_far = frame_.ray_t(px, py, frame_.far_z);
  std::vector<RaySegment> found;
  for (uint32_t k = 0; k < world_tets_.size(); ++k) {
    const WorldTet& t = world_tets_[k];
    if (px < t.xmin || px > t.xmax || py < t.ymin || py > t.ymax) continue;
    double lo = t_near, hi = t_far;
    bool inside = true;
    for (int f = 0; f < 4 && inside; ++f) {
      const Vec n{t.normal[f][0], t.normal[f][1], t.normal[f][2]};
      const double c = dot(n, sub(o, Vec{t.base[f][0], t.base[f][1], t.base[f][2]}));
      const double nd = dot(n, d);
      if (nd == 0) {
        inside = c <= t.slack[f];
        continue;
      }
      const double tb = (t.slack[f] - c) / nd;
      if (nd < 0) lo = std::max(lo, tb);
      else hi = std::min(hi, tb);
    }
    if (inside && lo < hi) found.push_back({lo, hi, 0, 0, k});
  }
  std::sort(found.begin(), found.end(), [](const RaySegment& a, const RaySegment& b) {
    return a.z_in != b.z_in ? a.z_in < b.z_in : a.z_out < b.z_out;
  });
  auto scalar_at = [&](const WorldTet& t, double depth) {
    const Vec q{o.x + depth * d.x - t.p0[0], o.y + depth * d.y - t.p0[1], o.z + depth * d.z - t.p0[2]};
    return t.s0 + t.grad[0] * q.x + t.grad[1] * q.y + t.grad[2] * q.z;
  };
  std::vector<RaySegment> pieces;
  double covered = -std::numeric_limits<double>::infinity();
  for (const RaySegment& s : found) {
    if (s.z_out <= covered) continue;
    const double zi = std::max(s.z_in, covered);
    const WorldTet& t = world_tets_[s.tet];
    pieces.push_back({zi, s.z_out, scalar_at(t, zi), scalar_at(t, s.z_out), s.tet});
    covered = s.z_out;
  }
  return pieces;
}

std::vector<RaySegment> BruteForce::segments(double px, double py) const {
  if (world_) return world_segments(px, py);
  std::vector<RaySegment> found;
  for (uint32_t k = 0; k < tets_.size(); ++k) {
    const Tet& t = tets_[k];
    if (px < t.xmin || px > t.xmax || py < t.ymin || py > t.ymax) continue;
    double zi, zo;
    if (clip(t, px, py, zi, zo)) found.push_back({zi, zo, 0, 0, k});
  }
  std::sort(found.begin(), found.end(), [](const RaySegment& a, const RaySegment& b) {
    return a.z_in != b.z_in ? a.z_in < b.z_in : a.z_out < b.z_out;
  });
  std::vector<RaySegment> pieces;
  double covered = -std::numeric_limits<double>::infinity();
  for (const RaySegment& s : found) {
    if (s.z_out <= covered) continue;
    double zi = std::max(s.z_in, covered);
    const Tet& t = tets_[s.tet];
    pieces.push_back({zi * pixel_size_, s.z_out * pixel_size_, scalar_at(t, px, py, zi),
                      scalar_at(t, px, py, s.z_out), s.tet});
    covered = s.z_out;
  }
  return pieces;
}

namespace {

// Solves the 4 x 4 system a x = b by Gaussian elimination with partial
// pivoting (a and b are overwritten); returns det(a), 0 when singular.
double solve4(double a[4][4], double b[4], double x[4]) {
  double det = 1;
  for (int c = 0; c < 4; ++c) {
    int pivot = c;
    for (int r = c + 1; r < 4; ++r)
      if (std::abs(a[r][c]) > std::abs(a[pivot][c])) pivot = r;
    if (a[pivot][c] == 0) return 0;
    if (pivot != c) {
      std::swap(a[pivot], a[c]);
      std::swap(b[pivot], b[c]);
      det = -det;
    }
    det *= a[c][c];
    for (int r = c + 1; r < 4; ++r) {
      const double f = a[r][c] / a[c][c];
      for (int k = c; k < 4; ++k) a[r][k] -= f * a[c][k];
      b[r] -= f * b[c];
    }
  }
  for (int r = 3; r >= 0; --r) {
    double v = b[r];
    for (int k = r + 1; k < 4; ++k) v -= a[r][k] * x[k];
    x[r] = v / a[r][r];
  }
  return det;
}

// The shading of RenderOptions::shading, written out again: each tet's
// gradient as the solution of s = g.p + c at its four points (not the
// library's Cramer rule), the points' volume-weighted means for smooth
// normals, barycentric weights by the same elimination, and Blinn-Phong
// on its own.
class ShadingReference {
 public:
  ShadingReference(const PreparedMesh& pm, const Shading& shading) : m_(pm.mesh), shading_(shading) {
    const std::vector<double>& s = pm.point_scalars();
    const size_t tets = m_.tet_count();
    grad_.resize(3 * tets);
    std::vector<double> volume(tets);
    for (size_t t = 0; t < tets; ++t) {
      double a[4][4], b[4], x[4];
      for (int k = 0; k < 4; ++k) {
        const uint32_t v = m_.tets[4 * t + k];
        a[k][0] = m_.x[v], a[k][1] = m_.y[v], a[k][2] = m_.z[v], a[k][3] = 1;
        b[k] = s[v];
      }
      const double det = solve4(a, b, x);
      for (int c = 0; c < 3; ++c) grad_[3 * t + c] = det == 0 ? 0 : x[c];
      volume[t] = std::abs(det) / 6;
    }
    if (shading.normals != Normals::smooth) return;
    point_grad_.assign(3 * m_.point_count(), 0);
    std::vector<double> weight(m_.point_count(), 0);
    for (size_t t = 0; t < tets; ++t)
      for (int k = 0; k < 4; ++k) {
        const uint32_t v = m_.tets[4 * t + k];
        for (int c = 0; c < 3; ++c) point_grad_[3 * v + c] += volume[t] * grad_[3 * t + c];
        weight[v] += volume[t];
      }
    for (size_t v = 0; v < weight.size(); ++v)
      for (int c = 0; c < 3; ++c) point_grad_[3 * v + c] = weight[v] > 0 ? point_grad_[3 * v + c] / weight[v] : 0;
  }

  Vec gradient(uint32_t tet, Vec q) const {
    if (point_grad_.empty()) return {grad_[3 * tet], grad_[3 * tet + 1], grad_[3 * tet + 2]};
    double a[4][4], b[4] = {q.x, q.y, q.z, 1}, w[4];
    for (int k = 0; k < 4; ++k) {
      const uint32_t v = m_.tets[4 * tet + k];
      a[0][k] = m_.x[v], a[1][k] = m_.y[v], a[2][k] = m_.z[v], a[3][k] = 1;
    }
    if (solve4(a, b, w) == 0) return {grad_[3 * tet], grad_[3 * tet + 1], grad_[3 * tet + 2]};
    Vec g{0, 0, 0};
    for (int k = 0; k < 4; ++k) {
      const uint32_t v = m_.tets[4 * tet + k];
      g = {g.x + w[k] * point_grad_[3 * v], g.y + w[k] * point_grad_[3 * v + 1], g.z + w[k] * point_grad_[3 * v + 2]};
    }
    return g;
  }

  // (D, S) of the shaded colour D c + S at world point q of the tet, seen
  // along the unit ray direction d; and the gradient opacity's factor.
  struct Light {
    double d = 1, s = 0, opacity = 1;
  };
  Light at(uint32_t tet, Vec q, Vec d) const {
    const Vec g = gradient(tet, q);
    const double length = std::sqrt(dot(g, g));
    Light l;
    l.opacity = gradient_opacity(length);
    if (!shading_.shade) return l;
    l.d = shading_.ambient;
    if (!(length > 0)) return l;
    const Vec v{-d.x, -d.y, -d.z};  // towards the eye
    Vec n{g.x / length, g.y / length, g.z / length};
    if (dot(n, v) < 0) n = {-n.x, -n.y, -n.z};
    Vec light = v;
    if (shading_.light_dir) {
      const Vec ld{shading_.light_dir->x, shading_.light_dir->y, shading_.light_dir->z};
      const double k = std::sqrt(dot(ld, ld));
      light = {ld.x / k, ld.y / k, ld.z / k};
    }
    l.d += shading_.diffuse * std::max(0.0, dot(n, light));
    const Vec h{light.x + v.x, light.y + v.y, light.z + v.z};
    const double hl = std::sqrt(dot(h, h));
    if (hl > 0 && shading_.specular > 0)
      l.s = shading_.specular * std::pow(std::max(0.0, dot(n, h) / hl), shading_.specular_power);
    return l;
  }

 private:
  const TetMesh& m_;
  const Shading& shading_;
  std::vector<double> grad_, point_grad_;

  double gradient_opacity(double g) const {
    const auto& p = shading_.gradient_opacity;
    if (p.empty()) return 1;
    if (g <= p.front().magnitude) return p.front().opacity;
    if (g >= p.back().magnitude) return p.back().opacity;
    size_t k = 0;
    while (p[k + 1].magnitude < g) ++k;
    const double f = (g - p[k].magnitude) / (p[k + 1].magnitude - p[k].magnitude);
    return (1 - f) * p[k].opacity + f * p[k + 1].opacity;
  }
};

// One ray's shading: the reference's gradients and the ray in world space.
struct ShadedRay {
  const ShadingReference* shading = nullptr;  // null: unshaded
  Vec origin{0, 0, 0}, direction{0, 0, 1};
  Vec at(double t) const { return {origin.x + t * direction.x, origin.y + t * direction.y, origin.z + t * direction.z}; }
};

// A premultiplied contribution lit: D rgb + S a, at most a per channel.
void light_contribution(const ShadingReference::Light& l, RayColor& c) {
  c.r = std::min(l.d * c.r + l.s * c.a, c.a);
  c.g = std::min(l.d * c.g + l.s * c.a, c.a);
  c.b = std::min(l.d * c.b + l.s * c.a, c.a);
}

// The segments cut where the ray ends (t_end).
std::vector<RaySegment> cut_at(std::vector<RaySegment> segs, double t_end) {
  std::vector<RaySegment> out;
  for (RaySegment s : segs) {
    if (s.z_in >= t_end) break;
    if (s.z_out > t_end) {
      s.s_out = s.s_in + (s.s_out - s.s_in) * (t_end - s.z_in) / (s.z_out - s.z_in);
      s.z_out = t_end;
    }
    out.push_back(s);
  }
  return out;
}

// Composite: front to back from `color`, stopping after the segment that
// reaches max_alpha, as the walk does. `reached` gets the depth where the
// opacity first reached depth_opacity (unchanged: never).
RayColor composite_from(RayColor color, const std::vector<RaySegment>& segs, const RenderOptions& o,
                        double& reached, const ShadedRay& shade = {}) {
  for (const RaySegment& s : segs) {
    const double length = s.z_out - s.z_in;
    // Shaded: the light at the segment's midpoint scales what the segment
    // adds (its colour D times, plus S times its opacity); the gradient
    // opacity scales its attenuation.
    ShadingReference::Light light;
    if (shade.shading) light = shade.shading->at(s.tet, shade.at(0.5 * (s.z_in + s.z_out)), shade.direction);
    const double inv_unit = light.opacity / o.unit_distance;
    const RayColor before = color;
    if (o.integrator == Integrator::paper) {
      ColorAttenuation f = o.transfer.at(s.s_in), b = o.transfer.at(s.s_out);
      f.a *= inv_unit;
      b.a *= inv_unit;
      integrate_paper(f, b, length, color);
    } else {
      integrate_exact(o.transfer, s.s_in, s.s_out, length, inv_unit, color);
    }
    if (shade.shading) {
      RayColor added{color.r - before.r, color.g - before.g, color.b - before.b, color.a - before.a};
      light_contribution(light, added);
      color = {before.r + added.r, before.g + added.g, before.b + added.b, color.a};
    }
    if (o.depth_opacity && color.a >= *o.depth_opacity && std::isinf(reached)) reached = s.z_out;
    if (color.a >= o.max_alpha) break;
  }
  return color;
}

// A value as a pixel: the transfer function's colour, the opacity its
// attenuation gives over one unit distance.
RayColor value_pixel(const RenderOptions& o, double s) {
  const ColorAttenuation v = o.transfer.at(s);
  const double opacity = 1 - std::exp(-v.a);
  return {v.r * opacity, v.g * opacity, v.b * opacity, opacity};
}

// Additive: \int c tau and \int tau over each segment, cut at every
// transfer-function point inside it; within a cut piece c and tau are
// linear, their product quadratic, so Simpson's rule is exact there.
RayColor additive_ray(const std::vector<RaySegment>& segs, const RenderOptions& o, double& reached) {
  double sum[4] = {0, 0, 0, 0};
  const double inv_unit = 1 / o.unit_distance;
  for (const RaySegment& s : segs) {
    std::vector<double> cuts = {0, 1};  // fractions along the segment
    for (const TransferPoint& p : o.transfer.points()) {
      const double u = (p.s - s.s_in) / (s.s_out - s.s_in);
      if (s.s_out != s.s_in && u > 0 && u < 1) cuts.push_back(u);
    }
    std::sort(cuts.begin(), cuts.end());
    const double length = s.z_out - s.z_in;
    auto at = [&](double u) { return o.transfer.at(s.s_in + u * (s.s_out - s.s_in)); };
    for (size_t k = 0; k + 1 < cuts.size(); ++k) {
      // Inner nodes nudged off the cuts, so each piece reads its own side of
      // a step in the transfer function.
      const double u0 = cuts[k], u1 = cuts[k + 1], w = (u1 - u0) * length;
      const double e = 1e-12 * (u1 - u0);
      const ColorAttenuation f = at(u0 + e), m = at(0.5 * (u0 + u1)), b = at(u1 - e);
      auto simpson = [&](double vf, double vm, double vb) { return w * (vf + 4 * vm + vb) / 6; };
      sum[0] += simpson(f.r * f.a, m.r * m.a, b.r * b.a) * inv_unit;
      sum[1] += simpson(f.g * f.a, m.g * m.a, b.g * b.a) * inv_unit;
      sum[2] += simpson(f.b * f.a, m.b * m.a, b.b * b.a) * inv_unit;
      sum[3] += simpson(f.a, m.a, b.a) * inv_unit;
    }
    if (o.depth_opacity && sum[3] >= *o.depth_opacity && std::isinf(reached)) reached = s.z_out;
  }
  return {std::min(sum[0], 1.0), std::min(sum[1], 1.0), std::min(sum[2], 1.0), std::min(sum[3], 1.0)};
}

// Isosurfaces, with the volume or alone: the ray's crossings of every
// value (normalised over [lo, hi]), each at the root of the segment's
// linear scalar, taken in depth order over the whole ray; the volume is
// integrated between consecutive events, and each surface composited over
// what lies behind. Crossings count on (front, back] of a segment. The ray
// stops where its opacity reaches max_alpha, in the volume or at a surface.
RayColor surfaces_ray(const std::vector<RaySegment>& segs, const RenderOptions& o, double lo, double hi,
                      bool volume, double& reached, const ShadedRay& shade) {
  struct Event {
    double t;
    size_t value;
  };
  const double scale = 255 / (hi - lo);
  RayColor color;
  double volume_depth = std::numeric_limits<double>::infinity(), surface = volume_depth;
  auto integrate_volume = [&](RaySegment piece) {
    if (!volume || !(piece.z_out > piece.z_in)) return;
    color = composite_from(color, {piece}, o, volume_depth, shade);
  };
  for (const RaySegment& s : segs) {
    std::vector<Event> events;
    for (size_t k = 0; k < o.iso_values.size(); ++k) {
      const double v = (o.iso_values[k] - lo) * scale;
      if (s.s_out == s.s_in) continue;
      const double u = (v - s.s_in) / (s.s_out - s.s_in);
      if (u > 0 && u <= 1) events.push_back({s.z_in + u * (s.z_out - s.z_in), k});
    }
    std::sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
    double t = s.z_in, sv = s.s_in;
    for (const Event& e : events) {
      const double se = (o.iso_values[e.value] - lo) * scale;
      integrate_volume({t, e.t, sv, se, s.tet});
      // (the volume in front made the ray opaque: the surface is not reached)
      if (color.a >= o.max_alpha) break;
      t = e.t;
      sv = se;
      const ColorAttenuation at = o.transfer.at(se);
      const glm::dvec3 c = o.iso_color ? *o.iso_color : glm::dvec3(at.r, at.g, at.b);
      const double a = o.iso_opacity, behind = 1 - color.a;
      RayColor lit{a * c.r, a * c.g, a * c.b, a};
      if (shade.shading && o.shading.shade)
        light_contribution(shade.shading->at(s.tet, shade.at(e.t), shade.direction), lit);
      color.r += behind * lit.r;
      color.g += behind * lit.g;
      color.b += behind * lit.b;
      color.a += behind * a;
      if (std::isinf(surface)) surface = e.t;
      if (color.a >= o.max_alpha) {
        reached = surface;
        return color;
      }
    }
    if (color.a < o.max_alpha) integrate_volume({t, s.z_out, sv, s.s_out, s.tet});
    if (color.a >= o.max_alpha) break;
  }
  reached = std::isfinite(surface) ? surface : volume_depth;
  return color;
}

// The ray's pixel in the options' blend mode, each written out on its own
// (not through the walk's ray modes). `reached`: the depth output.
RayColor integrate_ray(const std::vector<RaySegment>& all, const RenderOptions& o, double lo, double hi,
                       double t_end = std::numeric_limits<double>::infinity(),
                       double* reached = nullptr, const ShadedRay& shade = {}) {
  double depth = std::numeric_limits<double>::infinity();
  const std::vector<RaySegment> segs = cut_at(all, t_end);
  RayColor color;
  if (o.blend == BlendMode::isosurface || (o.blend == BlendMode::composite && !o.iso_values.empty())) {
    color = surfaces_ray(segs, o, lo, hi, o.blend == BlendMode::composite, depth, shade);
    if (reached) *reached = depth;
    return color;
  }
  auto opaque_at = [&](double z) {
    if (o.depth_opacity && color.a >= *o.depth_opacity) depth = z;
  };
  switch (o.blend) {
    case BlendMode::composite:
    case BlendMode::isosurface: color = composite_from({}, segs, o, depth, shade); break;
    case BlendMode::additive: color = additive_ray(segs, o, depth); break;
    case BlendMode::maximum:
    case BlendMode::minimum: {
      if (segs.empty()) break;
      const bool max = o.blend == BlendMode::maximum;
      double best = segs[0].s_in, z = segs[0].z_in;
      for (const RaySegment& s : segs)
        for (auto [v, zv] : {std::pair(s.s_in, s.z_in), std::pair(s.s_out, s.z_out)})
          if (max ? v > best : v < best) best = v, z = zv;
      color = value_pixel(o, best);
      opaque_at(z);
      break;
    }
    case BlendMode::average: {
      double sum = 0, length = 0;
      for (const RaySegment& s : segs) {
        sum += 0.5 * (s.s_in + s.s_out) * (s.z_out - s.z_in);
        length += s.z_out - s.z_in;
      }
      if (!(length > 0)) break;
      color = value_pixel(o, sum / length);
      opaque_at(segs[0].z_in);
      break;
    }
  }
  if (reached) *reached = depth;
  return color;
}

// Clamped and composited over the straight background, as render does.
void store_pixel(const RayColor& c, const glm::dvec4& bg, float* px) {
  const double bg_pre[4] = {bg.r * bg.a, bg.g * bg.a, bg.b * bg.a, bg.a};
  const double a = std::clamp(c.a, 0.0, 1.0);
  const double rgb[3] = {std::clamp(c.r, 0.0, 1.0), std::clamp(c.g, 0.0, 1.0), std::clamp(c.b, 0.0, 1.0)};
  for (int k = 0; k < 3; ++k) px[k] = float(rgb[k] + (1 - a) * bg_pre[k]);
  px[3] = float(a + (1 - a) * bg_pre[3]);
}

}  // namespace

void reference_pixel(const BruteForce& bf, const RenderOptions& o, double px, double py, float* rgba) {
  if (o.shading.active()) throw Error("reference_pixel: shading needs the mesh: use reference_render");
  store_pixel(integrate_ray(bf.segments(px, py), o, bf.scalar_lo(), bf.scalar_hi()), o.background, rgba);
}

ReferenceImage reference_render(const PreparedMesh& pm, const RenderOptions& o) {
  ViewFrame frame = make_view_frame(o.camera, pm.bounds);
  double lo = pm.scalar_min, hi = pm.scalar_max;
  if (o.scalar_range) std::tie(lo, hi) = *o.scalar_range;
  BruteForce bf(pm, frame, lo, hi);
  std::optional<ShadingReference> shading;
  if (o.shading.active()) shading.emplace(pm, o.shading);
  const int w = frame.width, h = frame.height;
  ReferenceImage out;
  out.image.width = w;
  out.image.height = h;
  out.image.rgba.assign(size_t(w) * h * 4, 0.0f);
  out.coverage.assign(size_t(w) * h, 0.0);
  if (o.depth_opacity) out.depth.assign(size_t(w) * h, 1.0f);
  tbb::parallel_for(0, h, [&](int j) {
    for (int i = 0; i < w; ++i) {
      const size_t p = size_t(j) * w + i;
      const double X = i + 0.5, Y = j + 0.5;
      std::vector<RaySegment> segs = bf.segments(X, Y);
      for (const RaySegment& s : segs) out.coverage[p] += s.z_out - s.z_in;
      // Opaque geometry: where the depth limit's window depth lies on the ray.
      double t_end = std::numeric_limits<double>::infinity();
      if (!o.depth_limit.empty() && o.depth_limit[p] >= 0 && o.depth_limit[p] < 1)
        t_end = frame.ray_t(X, Y, frame.z_of_window_depth(X, Y, o.depth_limit[p]));
      double reached;
      ShadedRay shade;
      if (shading) {
        const WorldRay ray = frame.ray(X, Y);
        shade = {&*shading, {ray.origin.x, ray.origin.y, ray.origin.z}, {ray.direction.x, ray.direction.y, ray.direction.z}};
      }
      store_pixel(integrate_ray(segs, o, lo, hi, t_end, &reached, shade), o.background, &out.image.rgba[4 * p]);
      if (o.depth_opacity && std::isfinite(reached))
        out.depth[p] = float(std::clamp(frame.window_depth(X, Y, frame.screen_z(X, Y, reached)), 0.0, 1.0));
    }
  });
  return out;
}

}  // namespace tetcast::verify
