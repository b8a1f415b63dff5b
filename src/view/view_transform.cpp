#include "view/view_transform.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <type_traits>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_access.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/matrix.hpp>
#include <tbb/parallel_for.h>

#include "tetcast/error.hpp"
#include "tetcast/huge_pages.hpp"

namespace tetcast {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void check_size(const Camera& camera) {
  if (camera.width <= 0 || camera.height <= 0 || camera.width > 32768 || camera.height > 32768)
    throw Error("image size must be between 1 and 32768 pixels per side");
}

// The default: orthographic, fitted to the bounding box.
ViewFrame fitted_frame(const Camera& camera, const Bounds& b) {
  if (!(camera.zoom > 0) || !std::isfinite(camera.zoom)) throw Error("zoom must be positive");
  double length = glm::length(camera.view_dir);
  if (!(length > 0) || !std::isfinite(length)) throw Error("view direction must be non-zero");
  ViewFrame f;
  f.view = camera.view_dir / length;
  glm::dvec3 up;
  if (camera.up) {
    up = *camera.up;
  } else {
    // +z unless the view is closer to parallel to z than to y.
    up = std::abs(f.view.z) <= std::abs(f.view.y) ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
  }
  glm::dvec3 right = glm::cross(f.view, up);
  double rl = glm::length(right);
  if (!(rl > 1e-9 * glm::length(up)))
    throw Error("up vector must not be zero or parallel to the view direction");
  f.right = right / rl;
  f.up = glm::cross(f.right, f.view);
  glm::dvec3 lo(b.lo[0], b.lo[1], b.lo[2]), hi(b.hi[0], b.hi[1], b.hi[2]);
  f.centre = 0.5 * (lo + hi);
  double r = 0.5 * glm::length(hi - lo);
  if (!(r > 0)) r = 1;  // a mesh of one point still gets a camera
  f.width = camera.width;
  f.height = camera.height;
  f.pixel_size = f.pixel_width = 2 * r / (camera.zoom * camera.height);
  // No clipping: the whole mesh lies within r of the centre, which is
  // also the depth range of the window depth.
  f.ndc_depth = {0, 0, 1 / r, 0};
  return f;
}

bool finite(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

glm::dmat3 from_rows(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  return glm::transpose(glm::dmat3(a, b, c));
}

ViewFrame orthographic_frame(const glm::dmat4& m, int width, int height) {
  ViewFrame f;
  f.width = width;
  f.height = height;
  const glm::dvec4 m0 = glm::row(m, 0), m1 = glm::row(m, 1), m2 = glm::row(m, 2);
  const glm::dvec3 gx = 0.5 * width * glm::dvec3(m0), gy = 0.5 * height * glm::dvec3(m1);
  const glm::dvec3 gz(m2);
  if (!(glm::length(gx) > 0 && glm::length(gy) > 0 && glm::length(gz) > 0))
    throw Error("camera matrices: the orthographic projection is singular");
  f.right = glm::normalize(gx);
  f.up = glm::normalize(gy);
  f.pixel_width = 1 / glm::length(gx);
  f.pixel_size = 1 / glm::length(gy);
  const glm::dvec3 across = glm::cross(f.up, f.right);
  if (!(glm::length(across) > 1e-9)) throw Error("camera matrices: the projection is singular");
  f.view = glm::normalize(across);
  const glm::dvec3 forward = glm::normalize(gz);
  const double cosine = glm::dot(f.view, forward);
  if (!(cosine > 1e-9))
    throw Error("camera matrices: the projection is mirrored (depth grows towards the viewer)");
  // Depth: unit speed along the rays, constant on the planes of constant
  // NDC depth (the near and far planes).
  f.depth_axis = forward / cosine;
  // The centre: the image centre at NDC depth 0.
  const glm::dmat3 a = from_rows(glm::dvec3(m0), glm::dvec3(m1), gz);
  if (!(std::abs(glm::determinant(a)) > 0)) throw Error("camera matrices: the projection is singular");
  f.centre = glm::inverse(a) * glm::dvec3(-m0.w, -m1.w, -m2.w);
  const double ndc_per_z = glm::length(gz) * cosine;
  f.ndc_depth = {0, 0, ndc_per_z, 0};
  f.near_z = -1 / ndc_per_z;
  f.far_z = 1 / ndc_per_z;
  f.ray_matrix = glm::inverse(from_rows(f.right, f.up, f.depth_axis));
  return f;
}

ViewFrame perspective_frame(const glm::dmat4& m, const glm::dmat4& projection, int width, int height) {
  ViewFrame f;
  f.width = width;
  f.height = height;
  f.perspective = true;
  const glm::dvec4 m0 = glm::row(m, 0), m1 = glm::row(m, 1), m3 = glm::row(m, 3);
  f.row_x = 0.5 * width * (m0 + m3);
  f.row_y = 0.5 * height * (m3 - m1);
  f.row_h = m3;
  const glm::dmat3 a = from_rows(glm::dvec3(f.row_x), glm::dvec3(f.row_y), glm::dvec3(f.row_h));
  if (!(std::abs(glm::determinant(a)) > 0)) throw Error("camera matrices: the projection is singular");
  f.ray_matrix = glm::inverse(a);
  f.eye = -(f.ray_matrix * glm::dvec3(f.row_x.w, f.row_y.w, f.row_h.w));
  // The projective map (X, Y, Z) = (row_x, row_y, -e4, row_h) must keep
  // orientation (its Jacobian's sign is that of the determinant).
  const glm::dmat4 s = glm::transpose(glm::dmat4(f.row_x, f.row_y, glm::dvec4(0, 0, 0, -1), f.row_h));
  if (!(glm::determinant(s) > 0)) throw Error("camera matrices: the projection is mirrored");
  // NDC depth = A / c + B / h (P's third row is (0, 0, A, B), its last
  // (0, 0, c, 0)) = A / c - B Z.
  const double pa = projection[2][2], pb = projection[3][2], pc = projection[2][3];
  f.ndc_depth = {0, 0, -pb, pa / pc};
  const double h_near = pb / (-1 - pa / pc), h_far = pb / (1 - pa / pc);
  if (!(h_near > 0 && h_far > h_near && std::isfinite(h_far)))
    throw Error("camera matrices: the perspective projection needs 0 < near < far");
  f.near_z = -1 / h_near;
  f.far_z = -1 / h_far;
  return f;
}

ViewFrame matrix_frame(const glm::dmat4& view, const glm::dmat4& projection, int width, int height) {
  if (!finite(view) || !finite(projection)) throw Error("camera matrices must be finite");
  if (view[0][3] != 0 || view[1][3] != 0 || view[2][3] != 0 || view[3][3] == 0)
    throw Error("camera matrices: the view matrix must be affine (last row 0 0 0 1)");
  const glm::dmat4 v = view / view[3][3];
  const glm::dmat4& p = projection;
  if (p[0][2] != 0 || p[1][2] != 0)
    throw Error("camera matrices: the projection's depth must not depend on x or y");
  const glm::dmat4 m = p * v;
  if (p[0][3] == 0 && p[1][3] == 0 && p[2][3] == 0 && p[3][3] != 0)
    return orthographic_frame(m / p[3][3], width, height);
  if (p[0][3] == 0 && p[1][3] == 0 && p[2][3] < 0 && p[3][3] == 0)
    return perspective_frame(m, p, width, height);
  throw Error("camera matrices: the projection must be perspective (last row 0 0 -1 0) or "
              "orthographic (0 0 0 1)");
}

// VTK's ResetCameraClippingRange, in short: the bounds' depth range along
// the view axis, a little wider; perspective near planes at least far/1000.
std::pair<double, double> fitted_clipping_range(const SceneCamera& c, const glm::dvec3& axis,
                                                const Bounds& b) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int k = 0; k < 8; ++k) {
    glm::dvec3 corner(b.lo[0], b.lo[1], b.lo[2]);
    if (k & 1) corner.x = b.hi[0];
    if (k & 2) corner.y = b.hi[1];
    if (k & 4) corner.z = b.hi[2];
    const double d = glm::dot(corner - c.position, axis);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  const double margin = 1e-3 * std::max(hi - lo, 1e-300) + 1e-12 * std::max(std::abs(lo), std::abs(hi));
  double near = lo - margin, far = hi + margin;
  if (!c.parallel) {
    if (far <= 0) far = 1;  // everything behind the camera: nothing to see
    near = std::max(near, 1e-3 * far);
  }
  return {near, far};
}

ViewFrame scene_frame(const SceneCamera& c, const Bounds& b, int width, int height) {
  const glm::dvec3 axis = c.focal_point - c.position;
  if (!(glm::length(axis) > 0) || !std::isfinite(glm::length(axis)))
    throw Error("scene camera: position and focal point must differ");
  if (!(glm::length(glm::cross(axis, c.view_up)) > 1e-9 * glm::length(axis) * glm::length(c.view_up)))
    throw Error("scene camera: view-up must not be zero or parallel to the view direction");
  const glm::dmat4 view = glm::lookAt(c.position, c.focal_point, c.view_up);
  auto [near, far] = c.clipping_range ? *c.clipping_range
                                      : fitted_clipping_range(c, glm::normalize(axis), b);
  const double aspect = double(width) / height;
  glm::dmat4 projection;
  if (c.parallel) {
    if (!(c.parallel_scale > 0) || !std::isfinite(c.parallel_scale))
      throw Error("scene camera: parallel scale must be positive");
    if (!(near < far)) throw Error("scene camera: the clipping range needs near < far");
    const double s = c.parallel_scale;
    projection = glm::ortho(-s * aspect, s * aspect, -s, s, near, far);
  } else {
    if (!(c.view_angle > 0 && c.view_angle < 180))
      throw Error("scene camera: view angle must be between 0 and 180 degrees");
    if (!(near > 0 && near < far)) throw Error("scene camera: the clipping range needs 0 < near < far");
    // The projection's depth rows hold far / near to about 1e-16: at 1e12
    // the far plane is still placed to 1e-4, beyond it not at all.
    if (!(far / near <= 1e12)) {
      char range[96];
      std::snprintf(range, sizeof range, "%g, %g", near, far);
      throw Error(std::string("scene camera: the clipping range ") + range +
                  " spans more than 1e12 (far / near): a perspective depth cannot hold it; raise near or lower far");
    }
    projection = glm::perspective(glm::radians(c.view_angle), aspect, near, far);
  }
  return matrix_frame(view, projection, width, height);
}

// The float frame's unit: the power of two at or above the bounding box's
// largest side (1 for a box of no size).
double float_unit(const Bounds& b) {
  double side = 0;
  for (int k = 0; k < 3; ++k) side = std::max(side, b.hi[k] - b.lo[k]);
  if (!std::isfinite(side)) side = std::numeric_limits<double>::max();  // (sides beyond 1.8e308)
  if (!(side > 0)) return 1;
  int exponent = 0;
  std::frexp(side, &exponent);  // side in [2^(e-1), 2^e)
  return std::ldexp(1.0, std::min(exponent, 1023));
}

ViewFrame any_view_frame(const Camera& camera, const Bounds& b) {
  if (camera.matrices)
    return matrix_frame(camera.matrices->view, camera.matrices->projection, camera.width, camera.height);
  if (camera.scene) return scene_frame(*camera.scene, b, camera.width, camera.height);
  ViewFrame f = fitted_frame(camera, b);
  f.depth_axis = f.view;
  f.ray_matrix = glm::inverse(from_rows(f.right, f.up, f.depth_axis));
  return f;
}

}  // namespace

ViewFrame make_view_frame(const Camera& camera, const Bounds& b) {
  check_size(camera);
  ViewFrame f = any_view_frame(camera, b);
  f.unit = float_unit(b);
  return f;
}

ScalarNormalisation::ScalarNormalisation(double lo_, double hi_) {
  if (!(hi_ > lo_)) {
    lo = lo_;
    return;  // (scale 0: every value maps to 0)
  }
  half = std::isfinite(hi_ - lo_) ? 1 : 0.5;
  lo = lo_ * half;
  scale = 255 / (hi_ * half - lo);
}

glm::dvec3 ViewFrame::project(const glm::dvec3& p) const {
  if (!perspective) {
    const glm::dvec3 d = p - centre;
    return {glm::dot(d, right) / pixel_width + 0.5 * width, 0.5 * height - glm::dot(d, up) / pixel_size,
            glm::dot(d, depth_axis)};
  }
  const glm::dvec4 q(p, 1);
  const double h = glm::dot(row_h, q);
  if (!(h > 0)) return {kNaN, kNaN, kNaN};
  return {glm::dot(row_x, q) / h, glm::dot(row_y, q) / h, -1 / h};
}

double ViewFrame::depth_of(const glm::dvec3& p) const {
  return perspective ? glm::dot(row_h, glm::dvec4(p, 1)) : glm::dot(p - centre, depth_axis);
}

double ViewFrame::near_depth() const { return perspective ? -1 / near_z : near_z; }

WorldRay ViewFrame::ray(double X, double Y) const {
  if (perspective) return {eye, glm::normalize(ray_matrix * glm::dvec3(X, Y, 1))};
  const glm::dvec3 uv((X - 0.5 * width) * pixel_width, (0.5 * height - Y) * pixel_size, 0);
  return {centre + ray_matrix * uv, view};
}

double ViewFrame::ray_scale(double X, double Y) const {
  return perspective ? glm::length(ray_matrix * glm::dvec3(X, Y, 1)) : 1;
}

double ViewFrame::ray_t(double X, double Y, double Z) const {
  return perspective ? -ray_scale(X, Y) / Z : Z;
}

double ViewFrame::screen_z(double X, double Y, double t) const {
  return perspective ? -ray_scale(X, Y) / t : t;
}

double ViewFrame::window_depth(double X, double Y, double Z) const {
  const double ndc = ndc_depth.x * X + ndc_depth.y * Y + ndc_depth.z * Z + ndc_depth.w;
  return 0.5 * (ndc + 1);
}

double ViewFrame::z_of_window_depth(double X, double Y, double depth) const {
  const double ndc = 2 * depth - 1;
  return (ndc - ndc_depth.x * X - ndc_depth.y * Y - ndc_depth.w) / ndc_depth.z;
}

namespace {

// (Float screen values: kFloatScreenLimit.)
template <class T>
T to_screen(double v) {
  if constexpr (std::is_same_v<T, float>) return float(clamp_to_float_screen(v));
  else return v;
}

// Where transform_points writes: the four arrays and, for float frames
// (the packet kernels'), the rows (pointers, so that the stores of one
// cannot be taken to alias the values of another and the loop vectorises).
template <class T>
struct ScreenOut {
  T *__restrict x, *__restrict y, *__restrict z, *__restrict s, *__restrict rows;
  void store(size_t i, double px, double py, double pz, double ps) const {
    const T v[4] = {to_screen<T>(px), to_screen<T>(py), to_screen<T>(pz), to_screen<T>(ps)};
    x[i] = v[0];
    y[i] = v[1];
    z[i] = v[2];
    s[i] = v[3];
    if constexpr (std::is_same_v<T, float>)
      for (int c = 0; c < 4; ++c) rows[4 * i + c] = v[c];
  }
};

template <class T>
void transform_points_to(const TetMesh& mesh, std::span<const double> scalar, std::span<const double> cell_scalar,
                         const ViewFrame& f, double lo, double hi, ScreenArrays<T>& out) {
  const size_t n = mesh.point_count();
  // (On huge pages: a first frame of a large mesh otherwise spends most
  // of Prep.II in the page faults of these arrays.)
  for (std::vector<T>* v : {&out.x, &out.y, &out.z, &out.s}) memory::resize_huge(*v, n);
  if constexpr (std::is_same_v<T, float>) memory::resize_huge(out.rows, 4 * n);
  const ScreenOut<T> o{out.x.data(), out.y.data(), out.z.data(), out.s.data(), out.rows.data()};
  const double *__restrict mx = mesh.x.data(), *__restrict my = mesh.y.data(), *__restrict mz = mesh.z.data();
  const double* __restrict ms = scalar.data();
  const double inv = 1 / f.pixel_size, inv_x = 1 / f.pixel_width;
  const double half_w = 0.5 * f.width, half_h = 0.5 * f.height;
  const ScalarNormalisation normalise(lo, hi);
  // Float frames: depths in the frame's unit (a power of two: exact).
  constexpr bool kFloat = std::is_same_v<T, float>;
  const double unit = kFloat ? f.unit : 1, inv_unit = 1 / unit;
  out.unit = unit;
  out.z_scale = kFloat ? f.float_z_scale() : 1;
  // One loop per projection, so that neither asks which per point.
  if (f.perspective) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 8192), [&](auto range) {
      for (size_t i = range.begin(); i != range.end(); ++i) {
        const glm::dvec4 q(mx[i], my[i], mz[i], 1);
        const double h = glm::dot(f.row_h, q), s = normalise(ms[i]);
        // Behind the eye there is no image: such points belong only to
        // near-zone tets, which the screen-space stages never read.
        const bool seen = h > 0;
        const double hu = h * inv_unit;  // h in the frame's unit
        o.store(i, seen ? glm::dot(f.row_x, q) / h : 0, seen ? glm::dot(f.row_y, q) / h : 0,
                seen ? -1 / hu : kFloatScreenLimit, seen ? s / hu : 0);
      }
    });
  } else {
    const glm::dvec3 c = f.centre, right = f.right, up = f.up, depth = f.depth_axis * inv_unit;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 8192), [&](auto range) {
      for (size_t i = range.begin(); i != range.end(); ++i) {
        // (The operations in glm::dot's order, as before: the same values.)
        const double dx = mx[i] - c.x, dy = my[i] - c.y, dz = mz[i] - c.z;
        o.store(i, (dx * right.x + dy * right.y + dz * right.z) * inv_x + half_w,
                half_h - (dx * up.x + dy * up.y + dz * up.z) * inv, dx * depth.x + dy * depth.y + dz * depth.z,
                normalise(ms[i]));
      }
    });
  }
  out.cell_s.resize(cell_scalar.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, out.cell_s.size(), 8192), [&](auto range) {
    for (size_t t = range.begin(); t != range.end(); ++t) out.cell_s[t] = to_screen<T>(normalise(cell_scalar[t]));
  });
}

}  // namespace

void transform_points(const TetMesh& mesh, const ViewFrame& f, double lo, double hi,
                      ScreenPoints& out) {
  transform_points_to(mesh, mesh.scalar, mesh.cell_scalar, f, lo, hi, out);
}

void transform_points(const TetMesh& mesh, const ViewFrame& f, double lo, double hi,
                      ScreenPointsF& out) {
  transform_points_to(mesh, mesh.scalar, mesh.cell_scalar, f, lo, hi, out);
}

void transform_points(const TetMesh& mesh, std::span<const double> scalar, std::span<const double> cell_scalar,
                      const ViewFrame& f, double lo, double hi, ScreenPoints& out) {
  transform_points_to(mesh, scalar, cell_scalar, f, lo, hi, out);
}

void transform_points(const TetMesh& mesh, std::span<const double> scalar, std::span<const double> cell_scalar,
                      const ViewFrame& f, double lo, double hi, ScreenPointsF& out) {
  transform_points_to(mesh, scalar, cell_scalar, f, lo, hi, out);
}

}  // namespace tetcast
