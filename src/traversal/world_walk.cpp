#include "traversal/world_walk.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include "connectivity/connectivity.hpp"
#include "scene/prepared_mesh.hpp"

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

// The linear field of a tet at a world point (barycentric weights),
// normalised (interpolated halved where the range overflows).
double field_at(const TetMesh& m, const std::vector<double>& scalar, const uint32_t* v, const glm::dvec3& q,
                const ScalarNormalisation& n) {
  const glm::dvec3 p0 = point(m, v[0]);
  const glm::dmat3 e(point(m, v[1]) - p0, point(m, v[2]) - p0, point(m, v[3]) - p0);
  const double det = glm::determinant(e);
  const double s0 = scalar[v[0]] * n.half;
  if (det == 0) return n.of_halved(s0);
  const glm::dvec3 w = glm::inverse(e) * (q - p0);
  auto d = [&](int k) { return scalar[v[k]] * n.half - s0; };
  return n.of_halved(s0 + w.x * d(1) + w.y * d(2) + w.z * d(3));
}

// A boundary face the ray enters through, at depth t.
struct Entry {
  double t;
  uint32_t face;
  int64_t index = -1;  // in the pixel list, or -1 for a cut boundary face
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
  const double to_screen_z = 1 / in.list_z_scale;  // (a power of two: exact)
  for (size_t k = 0; k < list.size(); ++k)
    out.push_back({in.frame->ray_t(X, Y, list[k].depth * to_screen_z), list[k].face, int64_t(k)});
  const TetMesh& m = in.mesh->mesh;
  const NearZone& zone = *in.zone;
  for (size_t k = 0; k < zone.boundary_faces.size(); ++k) {
    const double* box = &zone.boundary_boxes[4 * k];
    if (X < box[0] || X > box[1] || Y < box[2] || Y > box[3]) continue;
    double t;
    if (enters(m, zone.boundary_faces[k], ray, t)) out.push_back({t, zone.boundary_faces[k], -1});
  }
  std::sort(out.begin(), out.end(), [](const Entry& a, const Entry& b) {
    return a.t != b.t ? a.t < b.t : a.face < b.face;
  });
  return out;
}

// Where a part of the walk ended.
struct Stop {
  enum Kind { done, left, enter } kind;
  uint32_t face = 0;  // enter: the face handle to enter through next
  double t = 0;       // left, enter: where
};

template <class Mode>
class HybridRay {
 public:
  HybridRay(const WorldRayInputs& in, int i, int j, const RayParams& params, const RayDepth& depth)
      : in_(in), m_(in.mesh->mesh), f_(*in.frame), X_(i + 0.5), Y_(j + 0.5), ray_(f_.ray(X_, Y_)),
        depth_(depth), integrator_(params, depth, in.screen->cell_s.empty() ? nullptr : &in.screen->cell_s) {
    const bool ends = f_.perspective ? depth.z_end < 0 : depth.z_end < kInf;
    t_end_ = ends ? f_.ray_t(X_, Y_, depth.z_end) : kInf;
    step_limit_ = m_.tet_count() + 16;
  }

  // From tet (entered through face, -1 at the ray's start point) at depth
  // t; with `until_handover`, only until the screen walk could take over.
  Stop walk(uint32_t tet, int face, double t, bool until_handover = false) {
    steps_ = 0;  // the bound holds per walk: a ray may walk a part more than once
    Stop stop{Stop::enter, face_handle(tet, face < 0 ? 0 : face), t};
    bool start = face < 0;
    while (stop.kind == Stop::enter) {
      const uint32_t next = handle_tet(stop.face);
      const int in_face = start ? -1 : int(handle_face(stop.face));
      const bool in_screen = !start && screen_takes(stop.face);
      if (in_screen && until_handover) return stop;
      stop = in_screen ? screen_walk(stop.face, stop.t) : world_walk(next, in_face, stop.t);
      start = false;
    }
    return stop;
  }

  RayOutcome& outcome() { return out_; }
  RayIntegrator<Mode>& integrator() { return integrator_; }
  double t_end() const { return t_end_; }

  // Parts of a mesh may overlap in space: as on the screen walk, each
  // stretch is integrated once, from the part entered first. `covered` is
  // where the ray last left the mesh; what lies before it is walked, not
  // integrated again.
  double covered() const { return covered_; }
  void left_at(double t) { covered_ = std::max(covered_, t); }
  // Before the covered stretch's end by more than rounding: the list's
  // depths come from float tests on the packet path, and parts touching
  // along a face meet again there.
  bool inside_covered(double t) const { return t < covered_ - 1e-5 * std::abs(covered_); }

 private:
  const WorldRayInputs& in_;
  const TetMesh& m_;
  const ViewFrame& f_;
  const double X_, Y_;
  const WorldRay ray_;
  const RayDepth& depth_;
  RayIntegrator<Mode> integrator_;
  double t_end_;
  double covered_ = -kInf;
  uint64_t step_limit_, steps_ = 0;
  RayOutcome out_;

  double scalar(uint32_t tet, double t) const {
    if (!in_.mesh->cell_scalars().empty()) return in_.screen->cell_s[tet];
    return field_at(m_, in_.mesh->point_scalars(), &m_.tets[4 * tet], ray_.origin + t * ray_.direction, in_.scalar);
  }

  // The screen-space walk can take the ray into a tet through a face when
  // the tet is not near and its exact edge tests agree that the ray enters
  // there (where the ray grazes a face, the world-space choice of face and
  // the screen-space one can differ: then the world walk goes on).
  bool screen_takes(uint32_t handle) const {
    const uint32_t* v = &m_.tets[4 * handle_tet(handle)];
    if (in_.zone->near_tet(v)) return false;
    const walk_detail::TetEdges e = walk_detail::tet_edges(*in_.screen, v, X_, Y_);
    return e.face(int(handle_face(handle))).side() == -1;
  }

  Stop lost() {
    out_.lost = out_.fallback = true;
    return {Stop::done};
  }

  // World-space steps while in near tets.
  Stop world_walk(uint32_t tet, int in_face, double t) {
    for (;;) {
      if (++steps_ > step_limit_) return lost();
      const uint32_t* v = &m_.tets[4 * tet];
      int exit = -1;
      double t_exit = kInf;
      for (int k = 0; k < 4; ++k) {
        if (k == in_face) continue;
        const FacePlane p = face_plane(m_, v, k);
        if (!(glm::dot(p.normal, ray_.direction) > 0)) continue;  // not a way out
        const double tk = plane_t(p, ray_);
        if (tk < t_exit) {
          t_exit = tk;
          exit = k;
        }
      }
      if (exit < 0) return lost();
      t_exit = std::max(t_exit, t);
      const bool last = t_exit >= t_end_;
      const double t_back = std::min(t_exit, t_end_);
      if (t_back > covered_) {
        const double t_front = std::max(t, covered_);
        ++out_.samples;
        if (!integrator_.integrate(tet, scalar(tet, t_front), scalar(tet, t_back), t_back - t_front,
                                   f_.screen_z(X_, Y_, t_front), f_.screen_z(X_, Y_, t_back)))
          return {Stop::done};
      }
      if (last) return {Stop::done};
      const uint32_t next = in_.mesh->connectivity.neighbor(face_handle(tet, exit));
      if (next == kNoNeighbor) return {Stop::left, 0, t_exit};
      if (screen_takes(next)) return {Stop::enter, next, t_exit};
      tet = handle_tet(next);
      in_face = int(handle_face(next));
      t = t_exit;
    }
  }

  // The screen-space walk from a face at depth t, until the ray is done,
  // leaves the mesh or would enter a near tet.
  Stop screen_walk(uint32_t face, double t) {
    const PixelEntry entry{f_.screen_z(X_, Y_, t), face};
    bool done = false;
    const bool cut = covered_ > -kInf;
    const double z_covered = cut ? f_.screen_z(X_, Y_, covered_) : 0;
    auto visit = [&](Segment s) {
      if (cut) {  // the screen scalar is linear in screen Z
        if (s.z_back <= z_covered) return true;
        if (s.z_front < z_covered) {
          s.s_front += (s.s_back - s.s_front) * ((z_covered - s.z_front) / (s.z_back - s.z_front));
          s.z_front = z_covered;
        }
      }
      ++out_.samples;
      const bool go = integrator_.screen_segment(s);
      done = !go;
      return go;
    };
    auto may_enter = [&](uint32_t tet) { return !in_.zone->near_tet(&m_.tets[4 * tet]); };
    const RayOutcome o = walk_ray(*in_.mesh, *in_.screen, X_, Y_, std::span(&entry, 1), visit, may_enter);
    out_.degenerate |= o.degenerate;
    out_.fallback |= o.fallback;
    out_.lost |= o.lost;
    if (done || o.lost) return {Stop::done};
    const double t_stop = std::max(t, f_.ray_t(X_, Y_, o.stop_z));
    if (o.stop_face != kNoNeighbor) return {Stop::enter, o.stop_face, t_stop};
    return {Stop::left, 0, t_stop};
  }
};

// Both entry points: the whole ray, or (until_handover) its start.
template <class Mode>
RayStart trace(const WorldRayInputs& in, int i, int j, std::span<const PixelEntry> list,
               const RayParams& params, const RayDepth& depth, bool until_handover) {
  const ViewFrame& f = *in.frame;
  const double X = i + 0.5, Y = j + 0.5;
  HybridRay<Mode> ray(in, i, j, params, depth);
  const double t_start = f.ray_t(X, Y, f.near_z);
  const std::vector<Entry> entries = ray_entries(in, f.ray(X, Y), X, Y, list);
  auto result = [&](RayStart::Kind kind, PixelEntry entry = {}) {
    RayStart r{kind, ray.outcome(), entry};
    const RayEnd end = ray.integrator().end();
    r.outcome.color = end.color;
    r.outcome.depth_z = end.depth_z;
    return r;
  };
  // A cut boundary face beyond the hand-over would take the kernels into
  // a near tet, and a depth already output cannot be carried over: such
  // rays are cast whole here.
  size_t next = 0;  // the first entry not yet walked
  auto handover = [&](double t, PixelEntry entry) {
    // The kernels take over a colour only: other modes' states stay here.
    if (!Mode::kHandsOver) return result(RayStart::whole);
    // The kernels would integrate a covered stretch again, or miss a part
    // entered before t (their list holds only the entries beyond it).
    if (ray.inside_covered(t)) return result(RayStart::whole);
    for (size_t k = next; k < entries.size() && entries[k].t < t; ++k)
      if (entries[k].t >= t_start) return result(RayStart::whole);
    for (const Entry& e : entries)
      if (e.t > t && std::binary_search(in.zone->boundary_faces.begin(), in.zone->boundary_faces.end(), e.face))
        return result(RayStart::whole);
    if (ray.integrator().end().depth_z < kInf) return result(RayStart::whole);
    return result(RayStart::handover, entry);
  };
  Stop stop{Stop::left, 0, t_start};
  const size_t pixel = size_t(j) * f.width + i;
  const uint32_t start = in.zone->start_tet[pixel];
  // More than one tet holds the start (overlapping parts, or a start on a
  // shared face): each is walked from the start in turn, what the first
  // covered not again; such rays stay here whole.
  const auto more = in.zone->more_starts_of(pixel);
  if (!more.empty() && until_handover) return result(RayStart::whole);
  if (start != kNoTet && t_start < ray.t_end()) {
    stop = ray.walk(start, -1, t_start, until_handover);
    for (const auto& [p, tet] : more) {
      if (stop.kind == Stop::done) break;
      ray.left_at(stop.t);
      const double before = ray.covered();
      stop = ray.walk(tet, -1, t_start);
      // Another part, reaching further (a second start in the same part
      // retraces the covered stretch).
      if (stop.kind == Stop::left && stop.t > before + 1e-5 * std::abs(before)) ray.outcome().overlapped = true;
    }
  }
  for (;;) {
    if (stop.kind == Stop::done) return result(RayStart::done);
    if (stop.kind == Stop::enter)
      return handover(stop.t, PixelEntry{f.screen_z(X, Y, stop.t) * in.list_z_scale, stop.face});
    ray.left_at(stop.t);
    while (next < entries.size() && entries[next].t < t_start) ++next;  // behind the start
    if (next == entries.size() || entries[next].t >= ray.t_end()) return result(RayStart::done);
    const Entry& e = entries[next++];
    // Entered before where the ray left: parts overlap (touching parts
    // meet again at the same depth up to rounding).
    if (ray.inside_covered(e.t)) ray.outcome().overlapped = true;
    stop = ray.walk(handle_tet(e.face), int(handle_face(e.face)), e.t, until_handover);
    // Handed over at a list entry itself: keep its own depth, so the
    // kernels' list (this entry, then the deeper ones) has it once.
    if (stop.kind == Stop::enter && stop.face == e.face && stop.t == e.t && e.index >= 0)
      return handover(stop.t, list[size_t(e.index)]);
  }
}

}  // namespace

RayStart start_world_ray(const WorldRayInputs& in, int i, int j, std::span<const PixelEntry> list,
                         const RayParams& params, const RayDepth& depth) {
  return with_ray_mode(params, [&]<class Mode>(Mode) {
    return trace<Mode>(in, i, j, list, params, depth, true);
  });
}

RayOutcome cast_world_ray(const WorldRayInputs& in, int i, int j, std::span<const PixelEntry> list,
                          const RayParams& params, const RayDepth& depth) {
  return with_ray_mode(params, [&]<class Mode>(Mode) {
    return trace<Mode>(in, i, j, list, params, depth, false).outcome;
  });
}

}  // namespace tetcast
