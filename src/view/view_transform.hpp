#pragma once
// Prep.II: the per-frame transform of every point to screen space.
//
// Screen space: X grows to the right and Y downwards, in pixels, with the
// centre of pixel (i, j) at (i + 1/2, j + 1/2). Rays are the lines
// X, Y = const, travelling towards +Z. The map keeps tets positively
// oriented (its determinant is positive; mirrored cameras are refused).
//
// Orthographic cameras: a rotation, a scale and a reflection of Y; Z is the
// distance along the rays (world units).
//
// Perspective cameras: the projective map X = x/h, Y = y/h, Z = -1/h, with
// h the eye-space depth (the clip-space w). It maps planes to planes, so
// tets stay tets and the paper's screen-space walk holds unchanged; what
// changes is interpolation. A field linear in world space, divided by h, is
// linear in screen space, so the screen scalar is s/h and the walk
// recovers s = (s/h) * h with h = -1/Z (perspective-correct); the length of
// a segment is k(X, Y) * (h_back - h_front), k the ray's length per unit h.
// Points behind the eye have no image: the near zone (near_zone.hpp) keeps
// the rays that could meet them off the screen-space path.
//
// The float frames of the packet kernels measure depth in a unit of the
// mesh's size (ViewFrame::unit), so that float's range holds them at every
// scale of the coordinates; the double frames in world units.
#include <algorithm>
#include <limits>
#include <span>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "tetcast/mesh.hpp"
#include "tetcast/camera.hpp"

namespace tetcast {

// A pixel's ray in world space: point(t) = origin + t * direction (unit).
// t is the depth the walk reports: Z itself for orthographic frames, the
// distance from the eye for perspective ones.
struct WorldRay {
  glm::dvec3 origin, direction;
};

struct ViewFrame {
  int width = 0, height = 0;
  bool perspective = false;

  // Orthographic: X = (p - centre).right / pixel_width + width / 2,
  // Y = height / 2 - (p - centre).up / pixel_size, Z = (p - centre).depth_axis,
  // with `view` the unit ray direction. For the fitted default camera the
  // three are orthonormal and pixels square.
  glm::dvec3 centre{0}, right{1, 0, 0}, up{0, 1, 0}, view{0, 0, 1};
  // Z's gradient: `view` itself unless the projection is oblique (then
  // Z still grows at unit speed along the rays and is constant on the
  // near and far planes).
  glm::dvec3 depth_axis{0, 0, 1};
  double pixel_size = 1;   // world units per pixel, vertically
  double pixel_width = 1;  // and horizontally

  // Perspective: X = row_x.(p, 1) / h, Y = row_y.(p, 1) / h, h = row_h.(p, 1).
  glm::dvec4 row_x{0}, row_y{0}, row_h{0};
  glm::dvec3 eye{0};
  // Perspective: the ray direction per unit h at pixel (X, Y) is
  // ray_matrix (X, Y, 1). Orthographic: it maps (u, v, Z) in the
  // (right, up, depth_axis) frame back to world offsets from the centre.
  glm::dmat3 ray_matrix{1.0};

  // Screen Z of the near and far clipping planes (infinite: none), and the
  // projection's NDC depth as an affine function of screen space:
  // z_ndc = ndc_depth . (X, Y, Z, 1); window depth = (z_ndc + 1) / 2.
  double near_z = -std::numeric_limits<double>::infinity();
  double far_z = std::numeric_limits<double>::infinity();
  glm::dvec4 ndc_depth{0, 0, 1, 0};

  // The float frame's unit of length (the packet kernels'): a power of two
  // near the mesh's size, so that the depths and lengths the kernels see lie
  // near 1 whatever the scale of the coordinates (float spans 1e-38 to
  // 3e38; a grid scaled by 1e33 has squared lengths beyond it, one scaled by
  // 1e-39 has no normal float length at all). Powers of two scale without
  // rounding, so the float frame has the bits of an unscaled one of a mesh
  // of size about 1. The double frame is not scaled.
  double unit = 1;
  // Float screen Z = screen Z * this: Z / unit (orthographic) or, with h in
  // units, -1 / (h / unit) = Z * unit (perspective).
  double float_z_scale() const { return perspective ? unit : 1 / unit; }

  // The screen coordinates of a world point (h <= 0, behind the eye: NaN).
  glm::dvec3 project(const glm::dvec3& p) const;
  // Eye-space depth (perspective) or screen Z (orthographic) of a world
  // point: the quantity the near and far planes bound.
  double depth_of(const glm::dvec3& p) const;
  double near_depth() const;  // that quantity at the near plane
  WorldRay ray(double X, double Y) const;
  // The walk's depth t along the ray through (X, Y) at screen depth Z, and back.
  double ray_t(double X, double Y, double Z) const;
  double screen_z(double X, double Y, double t) const;
  // A segment's world length from its screen depths (orthographic: the
  // difference; perspective: k (h1 - h0) with h = -1/Z).
  double ray_scale(double X, double Y) const;  // k, or 1
  double window_depth(double X, double Y, double Z) const;
  double z_of_window_depth(double X, double Y, double depth) const;
};

// The camera's frame (docs/formats.md). Throws Error for a zero view
// direction, an up vector parallel to it, a bad size/zoom, a singular,
// mirrored or unsupported projection, or a bad clipping range.
ViewFrame make_view_frame(const Camera& camera, const Bounds& bounds);

// Screen values for the float kernels (coordinates, depths, normalised
// scalars) are clamped to +-kFloatScreenLimit on every path, so that a far
// point or a scalar far outside the range stays finite in float and its
// products with edge weights stay below float's 3.4e38.
inline constexpr double kFloatScreenLimit = 1e30;
inline double clamp_to_float_screen(double v) { return std::clamp(v, -kFloatScreenLimit, kFloatScreenLimit); }

// The scalar normalised to [0,255] over [lo, hi] (a constant field maps to
// 0). Where hi - lo exceeds double's range (scalars near +-1e308) both
// sides are halved first, which is exact; otherwise the value is that of
// (v - lo) * 255 / (hi - lo) as it always was. Values far beyond the range
// (fill values) are clamped to +-kFloatScreenLimit, on every path, so that
// neither precision overflows where they are interpolated.
struct ScalarNormalisation {
  double half = 1;   // 1, or 1/2 where hi - lo overflows
  double lo = 0;     // lo * half
  double scale = 0;  // 255 / (hi * half - lo * half); 0 for a constant field
  ScalarNormalisation() = default;
  ScalarNormalisation(double lo, double hi);
  // For a value already multiplied by `half` (interpolated so, say).
  double of_halved(double v) const { return clamp_to_float_screen((v - lo) * scale); }
  double operator()(double v) const { return of_halved(v * half); }
};

// Screen coordinates of every point and the scalar normalised to [0,255]
// (divided by h for perspective frames): double for the scalar reference
// path, float for the packet kernels, whose depths are in the frame's unit
// (ViewFrame::unit).
template <class T>
struct ScreenArrays {
  std::vector<T> x, y, z, s;
  // z = screen Z * z_scale; lengths along the rays are in `unit` world
  // units (1 and 1 for double frames, ViewFrame's for float ones).
  double z_scale = 1, unit = 1;
  // Float frames only: the same values side by side, x, y, z, s of point i
  // at rows[4 i .. 4 i + 3], for the packet walk (one 16-byte load per
  // point instead of four gathers).
  std::vector<T> rows;
  // Cell data rendered exactly: the normalised scalar of every tet (the
  // walk then uses it in place of s); empty for point data.
  std::vector<T> cell_s;
};
using ScreenPoints = ScreenArrays<double>;
using ScreenPointsF = ScreenArrays<float>;

// Normalises s to [0,255] over [lo, hi] (a constant field maps to 0). The
// float version rounds the double result, in parallel like the other.
void transform_points(const TetMesh& mesh, const ViewFrame& frame, double lo, double hi,
                      ScreenPoints& out);
void transform_points(const TetMesh& mesh, const ViewFrame& frame, double lo, double hi,
                      ScreenPointsF& out);
// The same with other scalars than the mesh's (one per point; one per tet
// for cell data rendered exactly, else empty).
void transform_points(const TetMesh& mesh, std::span<const double> scalar, std::span<const double> cell_scalar,
                      const ViewFrame& frame, double lo, double hi, ScreenPoints& out);
void transform_points(const TetMesh& mesh, std::span<const double> scalar, std::span<const double> cell_scalar,
                      const ViewFrame& frame, double lo, double hi, ScreenPointsF& out);

}  // namespace tetcast
