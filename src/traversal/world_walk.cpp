#include "traversal/world_walk.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include "connectivity/connectivity.hpp"
#include "render/prepared_mesh.hpp"

namespace tetcast {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

glm::dvec3 point(const TetMesh& m, uint32_t i) { return {m.x[i], m.y[i], m.z[i]}; }

// A face's plane, from its vertices in ascending global order so the two
// tets that share it compute the same numbers; `outward` orients it.
struct FacePlane {
  glm::dvec3 normal;  // outward
  glm::dvec3 base;
};

FacePlane face_plane(const TetMesh& m, const uint32_t* v, int f) {
  uint32_t w[3];
  for (int k = 0; k < 3; ++k) w[k] = v[kFaceVertices[f][k]];
  std::sort(w, w + 3);
  const glm::dvec3 a = point(m, w[0]);
  glm::dvec3 n = glm::cross(point(m, w[1]) - a, point(m, w[2]) - a);
  if (glm::dot(n, point(m, v[f]) - a) > 0) n = -n;  // v[f] is opposite face f
  return {n, a};
}

// Where the ray meets a plane (infinite when parallel).
double plane_t(const FacePlane& p, const WorldRay& ray) {
  const double nd = glm::dot(p.normal, ray.direction);
  return nd == 0 ? kInf : glm::dot(p.normal, p.base - ray.origin) / nd;
}

// The linear field of a tet at a world point (barycentric weights).
double field_at(const TetMesh& m, const uint32_t* v, const glm::dvec3& q, double lo, double scale) {
  const glm::dvec3 p0 = point(m, v[0]);
  const glm::dmat3 e(point(m, v[1]) - p0, point(m, v[2]) - p0, point(m, v[3]) - p0);
  const double det = glm::determinant(e);
  double s0 = m.scalar[v[0]];
  if (det == 0) return (s0 - lo) * scale;
  const glm::dvec3 w = glm::inverse(e) * (q - p0);
  const double s = s0 + w.x * (m.scalar[v[1]] - s0) + w.y * (m.scalar[v[2]] - s0) + w.z * (m.scalar[v[3]] - s0);
  return (s - lo) * scale;
}

// A boundary face the ray enters through, at depth t.
struct Entry {
  double t;
  uint32_t face;
};

// Does the ray cross the triangle of a boundary face from outside (closed
// test, a hair of tolerance)? Gives the depth.
bool enters(const TetMesh& m, uint32_t handle, const WorldRay& ray, double& t) {
  const uint32_t* v = &m.tets[4 * handle_tet(handle)];
  const int f = int(handle_face(handle));
  const FacePlane p = face_plane(m, v, f);
  if (!(glm::dot(p.normal, ray.direction) < 0)) return false;
  t = plane_t(p, ray);
  if (!std::isfinite(t)) return false;
  const glm::dvec3 q = ray.origin + t * ray.direction;
  const glm::dvec3 c[3] = {point(m, v[kFaceVertices[f][0]]), point(m, v[kFaceVertices[f][1]]),
                           point(m, v[kFaceVertices[f][2]])};
  // Barycentric weights of q (up to the common sign of the winding).
  const double n2 = glm::dot(p.normal, p.normal);
  double w[3];
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3& a = c[(k + 1) % 3];
    const glm::dvec3& b = c[(k + 2) % 3];
    w[k] = glm::dot(glm::cross(b - a, q - a), p.normal) / n2;
  }
  constexpr double tol = 1e-9;
  const bool positive = w[0] >= -tol && w[1] >= -tol && w[2] >= -tol;
  const bool negative = w[0] <= tol && w[1] <= tol && w[2] <= tol;
  return positive || negative;
}

std::vector<Entry> ray_entries(const WorldRayInputs& in, const WorldRay& ray, double X, double Y,
                               std::span<const PixelEntry> list) {
  std::vector<Entry> out;
  out.reserve(list.size() + 4);
  for (const PixelEntry& e : list) out.push_back({in.frame->ray_t(X, Y, e.depth), e.face});
  const TetMesh& m = in.mesh->mesh;
  for (uint32_t handle : in.zone->boundary_faces) {
    double t;
    if (enters(m, handle, ray, t)) out.push_back({t, handle});
  }
  std::sort(out.begin(), out.end(), [](const Entry& a, const Entry& b) {
    return a.t != b.t ? a.t < b.t : a.face < b.face;
  });
  return out;
}

}  // namespace

RayOutcome cast_world_ray(const WorldRayInputs& in, int i, int j, std::span<const PixelEntry> list,
                          const RayParams& params, const RayDepth& depth) {
  const TetMesh& m = in.mesh->mesh;
  const ViewFrame& f = *in.frame;
  const double X = i + 0.5, Y = j + 0.5;
  const WorldRay ray = f.ray(X, Y);
  const double t_start = f.ray_t(X, Y, f.near_z);
  // Perspective depths are negative (Z = -1/h): infinity or above means no end.
  const bool ends = f.perspective ? depth.z_end < 0 : depth.z_end < kInf;
  const double t_end = ends ? f.ray_t(X, Y, depth.z_end) : kInf;
  const bool per_cell = !m.cell_scalar.empty();
  const std::vector<Entry> entries = ray_entries(in, ray, X, Y, list);
  RayOutcome out;
  RayColor color;
  double depth_t = kInf;
  const uint64_t step_limit = m.tet_count() + 16;
  uint64_t steps = 0;
  auto scalar = [&](uint32_t tet, double t) {
    if (per_cell) return (m.cell_scalar[tet] - in.scalar_lo) * in.scalar_scale;
    return field_at(m, &m.tets[4 * tet], ray.origin + t * ray.direction, in.scalar_lo, in.scalar_scale);
  };
  // Walks from tet (entered through in_face, -1 at the start point) at
  // depth t; returns the depth where the ray left the mesh, or -inf when
  // it is done (ended, opaque, or lost).
  auto walk = [&](uint32_t tet, int in_face, double t) {
    for (;;) {
      if (++steps > step_limit) {
        out.lost = out.fallback = true;
        return -kInf;
      }
      const uint32_t* v = &m.tets[4 * tet];
      int exit = -1;
      double t_exit = kInf;
      for (int k = 0; k < 4; ++k) {
        if (k == in_face) continue;
        const FacePlane p = face_plane(m, v, k);
        if (!(glm::dot(p.normal, ray.direction) > 0)) continue;  // not a way out
        const double tk = plane_t(p, ray);
        if (tk < t_exit) {
          t_exit = tk;
          exit = k;
        }
      }
      if (exit < 0) {
        out.lost = out.fallback = true;
        return -kInf;
      }
      t_exit = std::max(t_exit, t);
      const bool last = t_exit >= t_end;
      const double t_back = std::min(t_exit, t_end);
      const double s_front = scalar(tet, t), s_back = scalar(tet, t_back);
      ++out.samples;
      if (params.integrator == Integrator::paper) {
        ColorAttenuation a = params.transfer->at(s_front), b = params.transfer->at(s_back);
        a.a *= params.inv_unit;
        b.a *= params.inv_unit;
        integrate_paper(a, b, t_back - t, color);
      } else {
        integrate_exact(*params.transfer, s_front, s_back, t_back - t, params.inv_unit, color);
      }
      if (color.a >= depth.depth_opacity && depth_t == kInf) depth_t = t_back;
      if (last || color.a >= params.max_alpha) return -kInf;
      const uint32_t next = in.mesh->connectivity.neighbor[face_handle(tet, exit)];
      if (next == kNoNeighbor) return t_exit;
      tet = handle_tet(next);
      in_face = int(handle_face(next));
      t = t_exit;
    }
  };
  double t = t_start;
  const uint32_t start = in.zone->start_tet[size_t(j) * f.width + i];
  if (start != kNoTet && t_start < t_end) t = walk(start, -1, t_start);
  for (const Entry& e : entries) {
    if (t == -kInf || e.t >= t_end) break;
    if (e.t < t) continue;  // behind the ray's start or a part already walked
    t = walk(handle_tet(e.face), int(handle_face(e.face)), e.t);
  }
  out.color = color;
  out.depth_z = depth_t == kInf ? kInf : f.screen_z(X, Y, depth_t);
  return out;
}

}  // namespace tetcast
