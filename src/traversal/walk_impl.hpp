#pragma once
// Template body of walk_ray (included by walk.hpp).
#include <algorithm>
#include <limits>

#include "connectivity/connectivity.hpp"
#include "scene/prepared_mesh.hpp"
#include "simd/edge_function.hpp"

namespace tetcast {
namespace walk_detail {

// The six edges of a tet as local vertex pairs (i < j).
inline constexpr int kEdges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
inline constexpr int edge_index(int i, int j) {
  // i < j
  return i == 0 ? j - 1 : i == 1 ? j + 1 : 5;
}

// Edge tests of all six edges of a tet at one pixel, each for the local
// direction i -> j (i < j); evaluated canonically by global index, so a
// face shared with a neighbour sees the same bits.
struct TetEdges {
  simd::EdgeTest e[6];
  simd::EdgeTest directed(int i, int j) const {
    if (i < j) return e[edge_index(i, j)];
    simd::EdgeTest t = e[edge_index(j, i)];
    return {-t.value, -t.sign};
  }
  simd::TriangleTest face(int f) const {
    const int* v = kFaceVertices[f];
    return {{directed(v[0], v[1]), directed(v[1], v[2]), directed(v[2], v[0])}};
  }
};

inline TetEdges tet_edges(const ScreenPoints& sp, const uint32_t* v, double px, double py) {
  TetEdges t;
  for (int k = 0; k < 6; ++k)
    t.e[k] = simd::directed_edge(sp.x.data(), sp.y.data(), v[kEdges[k][0]], v[kEdges[k][1]], px, py);
  return t;
}

inline double face_interpolate(const simd::TriangleTest& t, const std::vector<double>& f,
                               const uint32_t* v, int face) {
  const int* fv = kFaceVertices[face];
  return t.interpolate(f[v[fv[0]]], f[v[fv[1]]], f[v[fv[2]]]);
}

// The last resort when no face passes the edge tests (rounding near a
// vertex): the paper's rule, the face whose plane the ray meets first
// beyond z. Returns -1 when there is none.
inline int fallback_exit(const TetEdges& edges, const ScreenPoints& sp, const uint32_t* v,
                         int entry, double z) {
  int best = -1;
  double best_z = std::numeric_limits<double>::infinity();
  for (int f = 0; f < 4; ++f) {
    if (f == entry) continue;
    simd::TriangleTest t = edges.face(f);
    double sum = t.e[0].value + t.e[1].value + t.e[2].value;
    if (sum == 0) continue;
    double zf = face_interpolate(t, sp.z, v, f);
    if (zf >= z && zf < best_z) {
      best_z = zf;
      best = f;
    }
  }
  return best;
}

}  // namespace walk_detail

template <class Visit>
RayOutcome walk_ray(const PreparedMesh& pm, const ScreenPoints& sp, double px, double py,
                    std::span<const PixelEntry> entries, Visit&& visit) {
  return walk_ray(pm, sp, px, py, entries, visit, [](uint32_t) { return true; });
}

template <class Visit, class MayEnter>
RayOutcome walk_ray(const PreparedMesh& pm, const ScreenPoints& sp, double px, double py,
                    std::span<const PixelEntry> entries, Visit&& visit, MayEnter&& may_enter) {
  using namespace walk_detail;
  RayOutcome out;
  const TetMesh& mesh = pm.mesh;
  const uint64_t step_limit = mesh.tet_count() + 16;
  // Parts of a mesh may overlap in space (blocks never merged, a mesh
  // folded onto itself): each stretch of the ray is integrated once, from
  // the part entered first, as the reference does. `covered` is where the
  // ray last left the mesh; a part entered before it is walked, and its
  // segments are cut to what lies beyond.
  double covered = -std::numeric_limits<double>::infinity();
  for (const PixelEntry& entry : entries) {
    uint32_t tet = handle_tet(entry.face);
    int in_face = handle_face(entry.face);
    const uint32_t* v = &mesh.tets[4 * tet];
    TetEdges edges = tet_edges(sp, v, px, py);
    simd::TriangleTest in_test = edges.face(in_face);
    out.degenerate |= in_test.on_edge();
    double z = entry.depth;
    double s = face_interpolate(in_test, sp.s, v, in_face);
    for (uint64_t step = 0;; ++step) {
      if (step == step_limit) {  // a cycle: cannot happen with consistent tests
        out.fallback = out.lost = true;
        break;
      }
      int exit = -1;
      for (int f = 0; f < 4; ++f) {
        if (f != in_face && edges.face(f).side() == 1) {
          exit = f;
          break;
        }
      }
      if (exit < 0) {
        out.fallback = true;
        exit = fallback_exit(edges, sp, v, in_face, z);
        if (exit < 0) {
          out.lost = true;
          break;
        }
      }
      simd::TriangleTest ex = edges.face(exit);
      out.degenerate |= ex.on_edge();
      double z_back = z, s_back = s;
      const int* fv = kFaceVertices[exit];
      // A face seen edge-on contains the ray: the exit is where we are (the
      // linear fields of both tets agree on the shared face's plane).
      if (!simd::seen_edge_on(ex, sp.x.data(), sp.y.data(), v[fv[0]], v[fv[1]], v[fv[2]])) {
        z_back = std::max(z, face_interpolate(ex, sp.z, v, exit));
        s_back = face_interpolate(ex, sp.s, v, exit);
      }
      if (z_back > covered) {
        Segment seg{tet, z, z_back, s, s_back};
        if (z < covered) {
          seg.s_front = s + (s_back - s) * ((covered - z) / (z_back - z));
          seg.z_front = covered;
        }
        ++out.samples;
        if (!visit(seg)) return out;
      }
      uint32_t next = pm.connectivity.neighbor(face_handle(tet, exit));
      if (next == kNoNeighbor) {  // left this part of the mesh
        out.stop_z = z_back;
        covered = std::max(covered, z_back);
        // Parts touching along a face (duplicated points) meet again at
        // this depth up to rounding: only a deeper overlap counts.
        if (&entry != &entries.back()) {
          const double scale = std::max({std::abs(sp.z[v[fv[0]]]), std::abs(sp.z[v[fv[1]]]),
                                         std::abs(sp.z[v[fv[2]]])});
          out.overlapped |= (&entry)[1].depth < covered - 1e-9 * scale;
        }
        break;
      }
      if (!may_enter(handle_tet(next))) {
        out.stop_face = next;
        out.stop_z = z_back;
        return out;
      }
      tet = handle_tet(next);
      in_face = handle_face(next);
      v = &mesh.tets[4 * tet];
      edges = tet_edges(sp, v, px, py);
      z = z_back;
      s = s_back;
    }
  }
  return out;
}

}  // namespace tetcast
