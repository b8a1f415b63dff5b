#include "view/view_transform.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include <glm/geometric.hpp>
#include <tbb/parallel_for.h>

#include "tetcast/error.hpp"

namespace tetcast {

ViewFrame make_view_frame(const Camera& camera, const Bounds& b) {
  if (camera.width <= 0 || camera.height <= 0 || camera.width > 32768 || camera.height > 32768)
    throw Error("image size must be between 1 and 32768 pixels per side");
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
  f.pixel_size = 2 * r / (camera.zoom * camera.height);
  return f;
}

namespace {

// Float screen values are clamped to +-1e30, so that a far point or a
// scalar far outside --scalar-range stays finite in float (products of
// such values with edge weights stay below float's 3.4e38).
template <class T>
T to_screen(double v) {
  if constexpr (std::is_same_v<T, float>) return float(std::clamp(v, -1e30, 1e30));
  else return v;
}

template <class T>
void transform_points_to(const TetMesh& mesh, const ViewFrame& f, double lo, double hi,
                         ScreenArrays<T>& out) {
  const size_t n = mesh.point_count();
  out.x.resize(n);
  out.y.resize(n);
  out.z.resize(n);
  out.s.resize(n);
  const double inv = 1 / f.pixel_size;
  const double half_w = 0.5 * f.width, half_h = 0.5 * f.height;
  const double scale = hi > lo ? 255 / (hi - lo) : 0;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 8192), [&](auto range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      glm::dvec3 d(mesh.x[i] - f.centre.x, mesh.y[i] - f.centre.y, mesh.z[i] - f.centre.z);
      out.x[i] = to_screen<T>(glm::dot(d, f.right) * inv + half_w);
      out.y[i] = to_screen<T>(half_h - glm::dot(d, f.up) * inv);
      out.z[i] = to_screen<T>(glm::dot(d, f.view));
      out.s[i] = to_screen<T>((mesh.scalar[i] - lo) * scale);
    }
  });
  out.cell_s.resize(mesh.cell_scalar.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, out.cell_s.size(), 8192), [&](auto range) {
    for (size_t t = range.begin(); t != range.end(); ++t)
      out.cell_s[t] = to_screen<T>((mesh.cell_scalar[t] - lo) * scale);
  });
}

}  // namespace

void transform_points(const TetMesh& mesh, const ViewFrame& f, double lo, double hi,
                      ScreenPoints& out) {
  transform_points_to(mesh, f, lo, hi, out);
}

void transform_points(const TetMesh& mesh, const ViewFrame& f, double lo, double hi,
                      ScreenPointsF& out) {
  transform_points_to(mesh, f, lo, hi, out);
}

}  // namespace tetcast
