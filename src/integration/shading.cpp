#include "integration/shading.hpp"

#include <cmath>
#include <string>

#include <glm/geometric.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "tetcast/error.hpp"

namespace tetcast {
namespace {

constexpr const char* kNormalsNames[] = {"flat", "smooth"};

// The tet's points and values.
void tet_corners(const TetMesh& m, std::span<const double> scalars, uint32_t tet, glm::dvec3 p[4], double s[4]) {
  for (int k = 0; k < 4; ++k) {
    const uint32_t v = m.tets[4 * size_t(tet) + k];
    p[k] = {m.x[v], m.y[v], m.z[v]};
    s[k] = scalars[v];
  }
}

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

void check_coefficient(double v, const char* name) {
  if (!(std::isfinite(v) && v >= 0)) throw Error(std::string("shading: ") + name + " must be a finite number >= 0");
}

}  // namespace

const char* normals_name(Normals normals) { return kNormalsNames[int(normals)]; }

std::optional<Normals> parse_normals(std::string_view name) {
  for (size_t i = 0; i < std::size(kNormalsNames); ++i)
    if (name == kNormalsNames[i]) return Normals(i);
  return std::nullopt;
}

std::span<const char* const> normals_names() { return kNormalsNames; }

void check_shading(const Shading& s) {
  check_coefficient(s.ambient, "ambient");
  check_coefficient(s.diffuse, "diffuse");
  check_coefficient(s.specular, "specular");
  check_coefficient(s.specular_power, "specular power");
  if (s.light_dir && !(finite(*s.light_dir) && glm::length(*s.light_dir) > 0))
    throw Error("shading: the light direction must be a finite, non-zero vector");
  double last = -INFINITY;
  for (const GradientOpacityPoint& p : s.gradient_opacity) {
    if (!(std::isfinite(p.magnitude) && p.magnitude >= 0))
      throw Error("gradient opacity: magnitudes must be finite numbers >= 0");
    if (!(p.magnitude > last)) throw Error("gradient opacity: magnitudes must be strictly ascending");
    if (!(p.opacity >= 0 && p.opacity <= 1)) throw Error("gradient opacity: opacities must be in [0, 1]");
    last = p.magnitude;
  }
}

glm::dvec3 linear_tet_gradient(const glm::dvec3 p[4], const double s[4]) {
  // s(p) = s0 + g.(p - p0): g.e_k = s_k - s0 for the edges e_k = p_k - p0,
  // solved by Cramer's rule with the cross products of the edges.
  const glm::dvec3 e1 = p[1] - p[0], e2 = p[2] - p[0], e3 = p[3] - p[0];
  const glm::dvec3 c23 = glm::cross(e2, e3), c31 = glm::cross(e3, e1), c12 = glm::cross(e1, e2);
  const double det = glm::dot(e1, c23);
  if (det == 0) return glm::dvec3(0);
  return ((s[1] - s[0]) * c23 + (s[2] - s[0]) * c31 + (s[3] - s[0]) * c12) / det;
}

ShadingFrame::ShadingFrame(const TetMesh& mesh, std::span<const double> scalars, const Shading& shading,
                           bool tet_table, std::span<const double> point_gradients)
    : mesh_(mesh), scalars_(scalars), shading_(shading) {
  check_shading(shading);
  if (shading.light_dir) light_dir_ = glm::normalize(*shading.light_dir);
  const size_t tets = mesh.tet_count();
  if (shading.normals == Normals::smooth) {
    if (point_gradients.size() != 3 * mesh.point_count()) {
      own_point_grad_ = smooth_point_gradients(mesh, scalars);
      point_gradients = own_point_grad_;
    }
    point_grad_ = point_gradients;
    return;
  }
  if (!tet_table) return;
  tet_grad_.resize(3 * tets);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, tets, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t t = r.begin(); t != r.end(); ++t) {
      const glm::dvec3 g = gradient_of_tet(uint32_t(t));
      for (int k = 0; k < 3; ++k) tet_grad_[3 * t + k] = g[k];
    }
  });
}

glm::dvec3 ShadingFrame::gradient_of_tet(uint32_t tet) const {
  glm::dvec3 p[4];
  double s[4];
  tet_corners(mesh_, scalars_, tet, p, s);
  return linear_tet_gradient(p, s);
}

std::vector<double> smooth_point_gradients(const TetMesh& mesh, std::span<const double> scalars) {
  // Summed tet by tet into flat arrays.
  const size_t points = mesh.point_count(), tets = mesh.tet_count();
  std::vector<double> grad(3 * points, 0.0), volume(points, 0.0);
  for (size_t t = 0; t < tets; ++t) {
    glm::dvec3 p[4];
    double s[4];
    tet_corners(mesh, scalars, uint32_t(t), p, s);
    const glm::dvec3 g = linear_tet_gradient(p, s);
    const double v = std::abs(glm::dot(p[1] - p[0], glm::cross(p[2] - p[0], p[3] - p[0])));
    for (int k = 0; k < 4; ++k) {
      const uint32_t q = mesh.tets[4 * t + k];
      for (int c = 0; c < 3; ++c) grad[3 * q + c] += v * g[c];
      volume[q] += v;
    }
  }
  for (size_t q = 0; q < points; ++q)
    for (int c = 0; c < 3; ++c) grad[3 * q + c] = volume[q] > 0 ? grad[3 * q + c] / volume[q] : 0;
  return grad;
}

glm::dvec3 ShadingFrame::interpolated_gradient(uint32_t tet, const glm::dvec3& point) const {
  // Barycentric weights of the point: p - p0 = sum_k w_k e_k, by Cramer's
  // rule; w0 = 1 - w1 - w2 - w3.
  const uint32_t* v = &mesh_.tets[4 * size_t(tet)];
  glm::dvec3 p[4];
  for (int k = 0; k < 4; ++k) p[k] = {mesh_.x[v[k]], mesh_.y[v[k]], mesh_.z[v[k]]};
  const glm::dvec3 e1 = p[1] - p[0], e2 = p[2] - p[0], e3 = p[3] - p[0], d = point - p[0];
  const double det = glm::dot(e1, glm::cross(e2, e3));
  if (det == 0) return tet_gradient(tet);
  const double w1 = glm::dot(d, glm::cross(e2, e3)) / det, w2 = glm::dot(d, glm::cross(e3, e1)) / det,
               w3 = glm::dot(d, glm::cross(e1, e2)) / det;
  const double w[4] = {1 - w1 - w2 - w3, w1, w2, w3};
  glm::dvec3 g(0);
  for (int k = 0; k < 4; ++k)
    g += w[k] * glm::dvec3(point_grad_[3 * v[k]], point_grad_[3 * v[k] + 1], point_grad_[3 * v[k] + 2]);
  return g;
}

glm::dvec3 ShadingFrame::gradient(uint32_t tet, const glm::dvec3& point) const {
  return point_grad_.empty() ? tet_gradient(tet) : interpolated_gradient(tet, point);
}

PointLight ShadingFrame::light(uint32_t tet, const glm::dvec3& point, const glm::dvec3& direction) const {
  const glm::dvec3 g = gradient(tet, point);
  PointLight l;
  if (shading_.shade) l = blinn_phong(shading_, g, direction, light_dir_);
  l.opacity_scale = gradient_opacity_at(shading_.gradient_opacity, glm::length(g));
  return l;
}

// Per tet, 4 floats from row(normal, magnitude, out): the gradient's unit
// direction (up to sign, which the two-sided normal settles; zero for a
// zero gradient or a flat tet) and its magnitude. One square root and one
// division a tet (a shaded packet frame pays this per frame: Blunt Fin's
// 187 k tets took 6-9 ms on one thread through blinn_phong).
template <class Row>
void ShadingFrame::tet_rows(std::vector<float>& rows, Row&& row) const {
  const size_t tets = mesh_.tet_count();
  rows.assign(4 * tets, 0.0f);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, tets, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t t = r.begin(); t != r.end(); ++t) {
      glm::dvec3 p[4];
      double s[4];
      tet_corners(mesh_, scalars_, uint32_t(t), p, s);
      // The gradient times the determinant (Cramer's rule without its
      // division).
      const glm::dvec3 e1 = p[1] - p[0], e2 = p[2] - p[0], e3 = p[3] - p[0];
      const glm::dvec3 c23 = glm::cross(e2, e3);
      const glm::dvec3 g = (s[1] - s[0]) * c23 + (s[2] - s[0]) * glm::cross(e3, e1) + (s[3] - s[0]) * glm::cross(e1, e2);
      const double det = glm::dot(e1, c23), length2 = glm::dot(g, g);
      glm::dvec3 normal(0);
      double magnitude = 0;
      if (det != 0 && length2 > 0 && std::isfinite(length2)) {
        const double length = std::sqrt(length2);
        normal = g / length;
        magnitude = length / std::abs(det);
      }
      row(normal, magnitude, &rows[4 * t]);
    }
  });
}

void ShadingFrame::tet_light_rows(const glm::dvec3& direction, std::vector<float>& rows) const {
  // blinn_phong for one direction: with rays along one direction the half
  // vector is one vector.
  const glm::dvec3 to_eye = -direction;
  const glm::dvec3 to_light = light_dir_ == glm::dvec3(0) ? to_eye : light_dir_;
  const glm::dvec3 half_sum = to_light + to_eye;
  const double half_length = glm::length(half_sum);
  const bool specular = shading_.specular > 0 && half_length > 0;
  const glm::dvec3 half = specular ? half_sum / half_length : glm::dvec3(0);
  tet_rows(rows, [&](glm::dvec3 n, double magnitude, float* out) {
    double diffuse = 1, specular_term = 0;
    if (shading_.shade) {
      diffuse = shading_.ambient;
      if (n != glm::dvec3(0)) {
        if (glm::dot(n, to_eye) < 0) n = -n;
        diffuse += shading_.diffuse * std::max(glm::dot(n, to_light), 0.0);
        if (specular) specular_term = shading_.specular * std::pow(std::max(glm::dot(n, half), 0.0), shading_.specular_power);
      }
    }
    out[0] = float(diffuse);
    out[1] = float(specular_term);
    out[2] = float(gradient_opacity_at(shading_.gradient_opacity, magnitude));
  });
}

void ShadingFrame::tet_normal_rows(std::vector<float>& rows) const {
  tet_rows(rows, [&](const glm::dvec3& n, double magnitude, float* out) {
    for (int c = 0; c < 3; ++c) out[c] = float(n[c]);
    out[3] = float(gradient_opacity_at(shading_.gradient_opacity, magnitude));
  });
}

PointLight blinn_phong(const Shading& s, const glm::dvec3& g, const glm::dvec3& direction,
                       const glm::dvec3& light_dir) {
  PointLight l{s.ambient, 0, 1};
  const double magnitude = glm::length(g);
  if (!(magnitude > 0) || !std::isfinite(magnitude)) return l;
  const glm::dvec3 to_eye = -direction;
  glm::dvec3 n = g / magnitude;
  if (glm::dot(n, to_eye) < 0) n = -n;  // two-sided: the side facing the viewer
  const bool headlight = light_dir == glm::dvec3(0);
  const glm::dvec3 to_light = headlight ? to_eye : light_dir;
  l.diffuse_factor += s.diffuse * std::max(glm::dot(n, to_light), 0.0);
  const glm::dvec3 half = to_light + to_eye;
  const double half_length = glm::length(half);
  if (s.specular > 0 && half_length > 0)
    l.specular_term = s.specular * std::pow(std::max(glm::dot(n, half / half_length), 0.0), s.specular_power);
  return l;
}

double gradient_opacity_at(std::span<const GradientOpacityPoint> pts, double g) {
  if (pts.empty()) return 1;
  if (!(g > pts.front().magnitude)) return pts.front().opacity;
  for (size_t k = 1; k < pts.size(); ++k)
    if (g <= pts[k].magnitude) {
      const GradientOpacityPoint &a = pts[k - 1], &b = pts[k];
      return a.opacity + (b.opacity - a.opacity) * (g - a.magnitude) / (b.magnitude - a.magnitude);
    }
  return pts.back().opacity;
}

}  // namespace tetcast
