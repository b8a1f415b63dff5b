#include "view/near_zone.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>

#include <tbb/parallel_for.h>

#include "scene/prepared_mesh.hpp"

namespace tetcast {
namespace {

glm::dvec3 point(const TetMesh& m, uint32_t i) { return {m.x[i], m.y[i], m.z[i]}; }

// The near plane cuts a tet's edges at these points (3 or 4, in order
// around the section when 4); the tet's part beyond the plane projects
// into the bounding box of the section and its far corners.
struct Section {
  glm::dvec2 corner[4];
  int corners = 0;
  double lo[2], hi[2];  // screen box of the part beyond the near plane
};

// Where the edge a-b crosses the plane, computed from its lower-numbered
// end so the tets sharing the edge get the same point.
glm::dvec3 crossing(const TetMesh& m, uint32_t a, uint32_t b, double da, double db, double near) {
  if (a > b) {
    std::swap(a, b);
    std::swap(da, db);
  }
  const double l = (near - da) / (db - da);
  return point(m, a) + l * (point(m, b) - point(m, a));
}

// The screen box of a boundary face's part beyond the plane (the corners
// beyond it and the edges' crossings).
void face_box(const TetMesh& m, const ViewFrame& f, const uint32_t* w, const double* depth, double near,
              double* box) {
  box[0] = box[2] = std::numeric_limits<double>::infinity();
  box[1] = box[3] = -box[0];
  auto extend = [&](const glm::dvec3& q) {
    box[0] = std::min(box[0], q.x);
    box[1] = std::max(box[1], q.x);
    box[2] = std::min(box[2], q.y);
    box[3] = std::max(box[3], q.y);
  };
  for (int k = 0; k < 3; ++k) {
    if (depth[k] >= near) extend(f.project(point(m, w[k])));
    for (int l = k + 1; l < 3; ++l)
      if ((depth[k] < near) != (depth[l] < near)) extend(f.project(crossing(m, w[k], w[l], depth[k], depth[l], near)));
  }
  const double hair = 1e-6 * (1 + std::abs(box[0]) + std::abs(box[1]) + std::abs(box[2]) + std::abs(box[3]));
  box[0] -= hair;
  box[2] -= hair;
  box[1] += hair;
  box[3] += hair;
}

Section tet_section(const TetMesh& m, const ViewFrame& f, const uint32_t* v, const double* depth,
                    double near) {
  Section s;
  s.lo[0] = s.lo[1] = std::numeric_limits<double>::infinity();
  s.hi[0] = s.hi[1] = -s.lo[0];
  auto extend = [&](const glm::dvec3& q) {
    for (int k = 0; k < 2; ++k) {
      s.lo[k] = std::min(s.lo[k], q[k]);
      s.hi[k] = std::max(s.hi[k], q[k]);
    }
  };
  int before[4], after[4], nb = 0, na = 0;
  for (int k = 0; k < 4; ++k) (depth[k] < near ? before[nb++] : after[na++]) = k;
  for (int k = 0; k < na; ++k) extend(f.project(point(m, v[after[k]])));
  auto cut = [&](int b, int a) {
    const glm::dvec3 q = f.project(crossing(m, v[b], v[a], depth[b], depth[a], near));
    extend(q);
    s.corner[s.corners++] = {q.x, q.y};
  };
  if (nb == 2) {  // a quadrilateral: around it, the crossing edges b0a0, b0a1, b1a1, b1a0
    cut(before[0], after[0]);
    cut(before[0], after[1]);
    cut(before[1], after[1]);
    cut(before[1], after[0]);
  } else {
    for (int b = 0; b < nb; ++b)
      for (int a = 0; a < na; ++a) cut(before[b], after[a]);
  }
  return s;
}

// Closed point-in-convex-polygon test with a tolerance relative to its size.
// A section of no area (a tet touching the plane at a vertex or an edge)
// holds no start point: the tets around it that the plane does cut do.
bool section_contains(const Section& s, double px, double py) {
  const double size = std::max(s.hi[0] - s.lo[0], s.hi[1] - s.lo[1]);
  double area = 0;
  for (int k = 0; k < s.corners; ++k) {
    const glm::dvec2 a = s.corner[k], b = s.corner[(k + 1) % s.corners];
    area += a.x * b.y - a.y * b.x;
  }
  double extent = 0;
  for (int k = 0; k < s.corners; ++k)
    for (int l = k + 1; l < s.corners; ++l) extent = std::max(extent, glm::length(s.corner[k] - s.corner[l]));
  if (!(std::abs(area) > 1e-12 * extent * extent)) return false;
  double sign = 0;
  for (int k = 0; k < s.corners; ++k) {
    const glm::dvec2 a = s.corner[k], b = s.corner[(k + 1) % s.corners];
    const glm::dvec2 e = b - a;
    const double len = std::hypot(e.x, e.y);
    if (len == 0) continue;
    const double side = (e.x * (py - a.y) - e.y * (px - a.x)) / len;
    const double tol = 1e-9 * size + 1e-9;
    if (std::abs(side) <= tol) continue;
    if (sign == 0) sign = side;
    else if ((side > 0) != (sign > 0)) return false;
  }
  return true;
}

// Pixel centres i + 1/2 within [lo, hi], widened by a hair.
bool pixel_range(double lo, double hi, int n, int& first, int& last) {
  const double hair = 1e-6 * (1 + std::abs(lo) + std::abs(hi));
  if (!(lo <= hi)) return false;
  first = int(std::max(0.0, std::ceil(std::max(lo, -1.0) - 0.5 - hair)));
  last = int(std::min(double(n - 1), std::floor(std::min(hi, double(n) + 1) - 0.5 + hair)));
  return first <= last;
}

}  // namespace

NearZone build_near_zone(const PreparedMesh& pm, const ViewFrame& f) {
  NearZone zone;
  if (!std::isfinite(f.near_z)) return zone;
  const TetMesh& m = pm.mesh;
  const double near = f.near_depth();
  // Depth is affine in world space: if every corner of the bounding box is
  // beyond the near plane, so is every point (the usual camera, outside).
  bool corner_before = false;
  for (int k = 0; k < 8; ++k) {
    const glm::dvec3 c(k & 1 ? pm.bounds.hi[0] : pm.bounds.lo[0], k & 2 ? pm.bounds.hi[1] : pm.bounds.lo[1],
                       k & 4 ? pm.bounds.hi[2] : pm.bounds.lo[2]);
    corner_before |= !(f.depth_of(c) >= near);
  }
  if (!corner_before) return zone;
  const size_t n = m.point_count();
  std::vector<double> depth(n);
  std::atomic<bool> any{false};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 8192), [&](auto r) {
    bool found = false;
    for (size_t i = r.begin(); i != r.end(); ++i) {
      depth[i] = f.depth_of(point(m, uint32_t(i)));
      found |= depth[i] < near;
    }
    if (found) any = true;
  });
  if (!any) return zone;
  zone.before_near.resize(n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 16384), [&](auto r) {
    for (size_t i = r.begin(); i != r.end(); ++i) zone.before_near[i] = depth[i] < near;
  });

  const size_t pixels = size_t(f.width) * f.height;
  zone.pixel.assign(pixels, 0);
  zone.start_tet.assign(pixels, kNoTet);
  const size_t tets = m.tet_count();
  // The tets the plane cuts, found in parallel, then rasterised in order.
  std::vector<uint8_t> cut(tets);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, tets, 16384), [&](auto r) {
    for (size_t t = r.begin(); t != r.end(); ++t) {
      const uint32_t* v = &m.tets[4 * t];
      const int nb = zone.before_near[v[0]] + zone.before_near[v[1]] + zone.before_near[v[2]] + zone.before_near[v[3]];
      cut[t] = nb != 0 && nb != 4;
    }
  });
  for (size_t t = 0; t < tets; ++t) {
    if (!cut[t]) continue;
    const uint32_t* v = &m.tets[4 * t];
    ++zone.crossing_tets;
    const double d[4] = {depth[v[0]], depth[v[1]], depth[v[2]], depth[v[3]]};
    const Section s = tet_section(m, f, v, d, near);
    int i0, i1, j0, j1;
    if (!pixel_range(s.lo[0], s.hi[0], f.width, i0, i1) || !pixel_range(s.lo[1], s.hi[1], f.height, j0, j1))
      continue;
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const size_t p = size_t(j) * f.width + i;
        zone.pixel[p] = 1;
        if (!section_contains(s, i + 0.5, j + 0.5)) continue;
        if (zone.start_tet[p] == kNoTet) zone.start_tet[p] = uint32_t(t);
        else zone.more_starts.emplace_back(uint32_t(p), uint32_t(t));
      }
  }
  // Found in tet order: sorting by pixel keeps that order within a pixel.
  std::stable_sort(zone.more_starts.begin(), zone.more_starts.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  const Connectivity& c = pm.connectivity;
  for (size_t k = 0; k < c.boundary_faces.size(); ++k) {
    const uint32_t handle = c.boundary_faces[k];
    const uint32_t* w = &c.boundary_points[3 * k];  // the face's points, outward order
    const int before = zone.before_near[w[0]] + zone.before_near[w[1]] + zone.before_near[w[2]];
    if (before == 0 || before == 3) continue;  // in the lists, or never reached
    const double d[3] = {depth[w[0]], depth[w[1]], depth[w[2]]};
    double box[4];
    face_box(m, f, w, d, near, box);
    zone.boundary_faces.push_back(handle);
    zone.boundary_boxes.insert(zone.boundary_boxes.end(), box, box + 4);
  }
  return zone;
}

}  // namespace tetcast
