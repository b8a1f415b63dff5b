#pragma once
// A frame's shading (tetcast/shading.hpp) as the ray modes use it: the
// gradients of the scalar (per tet, or per point for smooth normals), and
// Blinn-Phong at a point of a ray.
//
// Per segment the gradient is constant (flat normals) or taken at the
// segment's midpoint (smooth), so the shaded emission D c + S, with
// D = ambient + diffuse max(n.l, 0) and S = specular max(n.h, 0)^p, is
// constant along it; both integrators are linear in the emitted colour,
// so the shaded segment adds D (its colour) + S (its opacity) where the
// unshaded one added its colour (docs/design.md, "Shading").
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "integration/integrator.hpp"
#include "tetcast/mesh.hpp"
#include "tetcast/shading.hpp"

namespace tetcast {

// A ray in world space: origin + t direction (unit), t the world distance.
struct RayLine {
  glm::dvec3 origin{0}, direction{0, 0, 1};
  glm::dvec3 at(double t) const { return origin + t * direction; }
};

// The light's factors at one point: the shaded colour is diffuse_factor
// times the colour plus specular_term (white light); the volume's
// attenuation there is multiplied by opacity_scale.
struct PointLight {
  double diffuse_factor = 1, specular_term = 0, opacity_scale = 1;
};

// The gradient of the scalar that is linear over the tet of points
// p[0..3] with values s[0..3]; zero for a flat tet.
glm::dvec3 linear_tet_gradient(const glm::dvec3 p[4], const double s[4]);

// The gradients of a frame (world units, data units of the scalar): the
// points' for smooth normals; for flat ones each tet's, kept in a table
// where the scalar walk reads them once per segment, made from the tet
// where they are needed once (the packet walk's light rows).
class ShadingFrame {
 public:
  // `scalars`: one per point of `mesh` (point data only: cell data has no
  // gradient); both must outlive the frame. `tet_table`: keep flat
  // normals' gradients (24 bytes a tet). `point_gradients`: smooth
  // normals' (smooth_point_gradients of these scalars) when the caller
  // keeps them, else made here; they must outlive the frame. Throws Error
  // for bad settings.
  ShadingFrame(const TetMesh& mesh, std::span<const double> scalars, const Shading& shading, bool tet_table = true,
               std::span<const double> point_gradients = {});

  const Shading& settings() const { return shading_; }
  // The gradient at `point` of tet `tet` (flat: the tet's own).
  glm::dvec3 gradient(uint32_t tet, const glm::dvec3& point) const;
  // The light at `point` of `tet` seen along `direction` (the ray's).
  PointLight light(uint32_t tet, const glm::dvec3& point, const glm::dvec3& direction) const;
  uint64_t bytes() const { return 8 * (tet_grad_.size() + own_point_grad_.size()); }

  // Whether a ray's light is constant in each tet (flat normals): then the
  // packet walk lights the frame from rows of 4 floats per tet, with G the
  // gradient opacity's factor on the tet's attenuation (1 without it).
  bool flat() const { return shading_.normals == Normals::flat; }
  // For rays along `direction` (unit): D and S of the light (1 and 0
  // without `shade`), G, 0.
  void tet_light_rows(const glm::dvec3& direction, std::vector<float>& rows) const;
  // For rays of many directions: the unit normal (zero where the gradient
  // is), G.
  void tet_normal_rows(std::vector<float>& rows) const;
  // The unit direction towards the light; zero: the headlight.
  const glm::dvec3& light_direction() const { return light_dir_; }
  // Smooth normals: the points' gradients, 3 per point (empty for flat).
  std::span<const double> point_gradients() const { return point_grad_; }

 private:
  const TetMesh& mesh_;
  std::span<const double> scalars_;
  Shading shading_;
  glm::dvec3 light_dir_{0};  // unit; zero: the headlight
  std::vector<double> tet_grad_;    // 3 per tet, or empty: made from the tet
  std::vector<double> own_point_grad_;  // (when the caller keeps none)
  std::span<const double> point_grad_;  // 3 per point; smooth normals only
  glm::dvec3 tet_gradient(uint32_t tet) const {
    if (tet_grad_.empty()) return gradient_of_tet(tet);
    return {tet_grad_[3 * tet], tet_grad_[3 * tet + 1], tet_grad_[3 * tet + 2]};
  }
  glm::dvec3 gradient_of_tet(uint32_t tet) const;
  template <class Row>
  void tet_rows(std::vector<float>& rows, Row&& row) const;
  glm::dvec3 interpolated_gradient(uint32_t tet, const glm::dvec3& point) const;
};

// Smooth normals' gradients: each point's the mean of its tets' gradients
// weighted by their volumes, 3 per point (in tet order, so that they do
// not depend on the thread count). View-independent: a renderer keeps them
// for the frames of one set of scalars (PreparedMesh::kept_point_gradients).
std::vector<double> smooth_point_gradients(const TetMesh& mesh, std::span<const double> scalars);

// Blinn-Phong of a gradient g seen along `direction` (unit, from the eye),
// two-sided (the normal turned to face the viewer), with `light_dir`
// (unit, towards the light; zero: the headlight, -direction). A zero
// gradient has no normal: only the ambient term.
PointLight blinn_phong(const Shading& shading, const glm::dvec3& g, const glm::dvec3& direction,
                       const glm::dvec3& light_dir);

// vtkVolumeProperty's gradient opacity at magnitude g; 1 when empty.
double gradient_opacity_at(std::span<const GradientOpacityPoint> points, double g);

// A premultiplied contribution `added` (the segment's, or a surface's
// colour) shaded: D rgb + S a, each channel at most its opacity (with
// specular light or ambient + diffuse above 1 the shaded colour could pass
// it, and a premultiplied colour above its opacity is no colour).
inline void shade_contribution(const PointLight& l, RayColor& added) {
  auto channel = [&](double c) {
    const double v = l.diffuse_factor * c + l.specular_term * added.a;
    return v > added.a ? added.a : v;
  };
  added.r = channel(added.r);
  added.g = channel(added.g);
  added.b = channel(added.b);
}

// Throws Error naming what is wrong with `shading`.
void check_shading(const Shading& shading);

}  // namespace tetcast
