#include "connectivity/connectivity.hpp"

#include <algorithm>
#include <mutex>
#include <atomic>
#include <cmath>
#include <numeric>
#include <sstream>

#include <tbb/parallel_for.h>

#include "tetcast/error.hpp"

namespace tetcast {
namespace {

// Six times the signed volume, and the cube of the longest edge, so that
// "zero volume" can be judged relative to the tet's own size.
struct TetShape {
  double volume6;
  double scale3;
};

TetShape tet_shape(const TetMesh& m, const uint32_t* v) {
  double e[3][3];
  for (int k = 0; k < 3; ++k) {
    e[k][0] = m.x[v[k + 1]] - m.x[v[0]];
    e[k][1] = m.y[v[k + 1]] - m.y[v[0]];
    e[k][2] = m.z[v[k + 1]] - m.z[v[0]];
  }
  double det = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
               e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
               e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
  double longest2 = 0;
  auto len2 = [&](uint32_t a, uint32_t b) {
    double dx = m.x[a] - m.x[b], dy = m.y[a] - m.y[b], dz = m.z[a] - m.z[b];
    return dx * dx + dy * dy + dz * dz;
  };
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) longest2 = std::max(longest2, len2(v[i], v[j]));
  return {det, longest2 * std::sqrt(longest2)};
}

// Relative volume below which a tet counts as flat. Far above rounding
// (~1e-16) and far below any tet a solver would produce.
constexpr double kDegenerateRelativeVolume = 1e-12;

enum TetState : uint8_t { kKeep, kFlat, kInverted };

// Orients tets positively in place and marks flat ones.
std::vector<uint8_t> orient_tets(TetMesh& mesh, Connectivity& conn) {
  const size_t n = mesh.tet_count();
  std::vector<uint8_t> state(n, kKeep);
  std::atomic<uint64_t> flipped{0};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](auto range) {
    uint64_t local = 0;
    for (size_t t = range.begin(); t != range.end(); ++t) {
      uint32_t* v = &mesh.tets[4 * t];
      TetShape shape = tet_shape(mesh, v);
      if (!(std::abs(shape.volume6) > kDegenerateRelativeVolume * shape.scale3)) {
        state[t] = kFlat;
      } else if (shape.volume6 < 0) {
        std::swap(v[2], v[3]);
        ++local;
      }
    }
    flipped += local;
  });
  conn.reoriented = flipped.load();
  return state;
}

// A face in its bucket (keyed by its smallest vertex): the other two
// vertices in ascending order, and the handle of the tet face.
struct BucketFace {
  uint32_t mid, high, handle;
};

// True when the outward order (p,q,r) is an even permutation (a rotation)
// of the ascending order. The two tets of an interior triangle must see it
// with opposite parity, i.e. lie on opposite sides of it.
bool even_order(uint32_t p, uint32_t q, uint32_t r) {
  return int(p < q) + int(q < r) + int(r < p) == 2;
}

struct FaceBuckets {
  std::vector<uint32_t> offset;  // per vertex, prefix sums
  std::vector<BucketFace> faces;
};

// Counting sort of the 4n faces by smallest vertex, in parallel: the
// slots within a bucket are taken in any order (atomic counters), and
// match_bucket sorts each bucket, so the result does not depend on it.
FaceBuckets bucket_faces(const TetMesh& mesh) {
  const size_t n = mesh.tet_count();
  FaceBuckets b;
  b.offset.assign(mesh.point_count() + 1, 0);
  auto sorted_face = [&](size_t t, int f, uint32_t out[3]) {
    const uint32_t* v = &mesh.tets[4 * t];
    out[0] = v[kFaceVertices[f][0]];
    out[1] = v[kFaceVertices[f][1]];
    out[2] = v[kFaceVertices[f][2]];
    std::sort(out, out + 3);
  };
  auto for_faces = [&](auto&& fn) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](auto range) {
      for (size_t t = range.begin(); t != range.end(); ++t)
        for (int f = 0; f < 4; ++f) {
          uint32_t s[3];
          sorted_face(t, f, s);
          fn(t, f, s);
        }
    });
  };
  for_faces([&](size_t, int, const uint32_t* s) {
    std::atomic_ref<uint32_t>(b.offset[s[0] + 1]).fetch_add(1, std::memory_order_relaxed);
  });
  std::partial_sum(b.offset.begin(), b.offset.end(), b.offset.begin());
  std::vector<uint32_t> cursor(b.offset.begin(), b.offset.end() - 1);
  b.faces.resize(4 * n);
  for_faces([&](size_t t, int f, const uint32_t* s) {
    const uint32_t at = std::atomic_ref<uint32_t>(cursor[s[0]]).fetch_add(1, std::memory_order_relaxed);
    b.faces[at] = {s[1], s[2], face_handle(uint32_t(t), f)};
  });
  return b;
}

std::string face_text(uint32_t a, uint32_t b, uint32_t c) {
  return "points " + std::to_string(a) + ", " + std::to_string(b) + ", " + std::to_string(c);
}

// Links of the input tets, before anything is dropped.
struct Links {
  std::vector<uint32_t> neighbor;  // 4 per input tet
  std::vector<uint8_t> conflict;   // 1 where the two tets lie on the same side
  std::atomic<uint64_t> triangles{0}, boundary{0};
  std::atomic<uint64_t> non_manifold{0};  // triangles of three or more tets
  std::string first_non_manifold;
};

// Matches the faces of one bucket. A triangle of three or more tets (the
// mesh overlaps itself there) links none of them: it is boundary on every
// side, so rays leave and the pixel lists take them on again. Returns the
// description of the first such triangle, or "".
std::string match_bucket(const TetMesh& mesh, const std::vector<uint8_t>& state, uint32_t low,
                         BucketFace* begin, BucketFace* end, Links& links) {
  std::sort(begin, end, [](const BucketFace& a, const BucketFace& b) {
    return a.mid != b.mid ? a.mid < b.mid : a.high != b.high ? a.high < b.high : a.handle < b.handle;
  });
  auto parity = [&](uint32_t h) {
    const uint32_t* v = &mesh.tets[4 * handle_tet(h)];
    const int* fv = kFaceVertices[handle_face(h)];
    return even_order(v[fv[0]], v[fv[1]], v[fv[2]]);
  };
  uint64_t boundary = 0, triangles = 0, non_manifold = 0;
  std::string first;
  for (BucketFace* run = begin; run != end;) {
    BucketFace* stop = run + 1;
    while (stop != end && stop->mid == run->mid && stop->high == run->high) ++stop;
    ++triangles;
    const size_t count = size_t(stop - run);
    boundary += count == 1;
    if (count > 2) {
      ++non_manifold;
      if (first.empty()) {
        std::string tets;
        for (BucketFace* f = run; f != stop; ++f)
          tets += (f == run ? "" : ", ") + std::to_string(handle_tet(f->handle));
        first = "the triangle (" + face_text(low, run->mid, run->high) + ") is shared by " +
                std::to_string(count) + " tets (" + tets + ")";
      }
    }
    if (count == 2 && state[handle_tet(run[0].handle)] == kKeep &&
        state[handle_tet(run[1].handle)] == kKeep) {
      uint32_t a = run[0].handle, b = run[1].handle;
      links.neighbor[a] = b;
      links.neighbor[b] = a;
      links.conflict[a] = links.conflict[b] = parity(a) == parity(b);
    }
    run = stop;
  }
  links.boundary += boundary;
  links.triangles += triangles;
  links.non_manifold += non_manifold;
  return first;
}

void match_faces(const TetMesh& mesh, const std::vector<uint8_t>& state, Links& links) {
  FaceBuckets b = bucket_faces(mesh);
  links.neighbor.assign(4 * mesh.tet_count(), kNoNeighbor);
  links.conflict.assign(4 * mesh.tet_count(), 0);
  const uint32_t points = uint32_t(mesh.point_count());
  // The lowest bucket with a non-manifold triangle names it, whatever the threads.
  std::mutex first_lock;
  uint32_t first_bucket = points;
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, points, 1024), [&](auto range) {
    for (uint32_t v = range.begin(); v != range.end(); ++v) {
      std::string bad = match_bucket(mesh, state, v, &b.faces[b.offset[v]], &b.faces[b.offset[v + 1]], links);
      if (bad.empty()) continue;
      std::lock_guard<std::mutex> hold(first_lock);
      if (v < first_bucket) {
        first_bucket = v;
        links.first_non_manifold = std::move(bad);
      }
    }
  });
}

// An inverted tet, once oriented, sees most of its shared faces with the
// same parity as the neighbour: it is folded over them. Such tets are
// dropped; a conflict that remains means the fold cannot be located.
void drop_inverted(const TetMesh& mesh, Links& links, std::vector<uint8_t>& state) {
  const size_t n = mesh.tet_count();
  for (size_t t = 0; t < n; ++t) {
    if (state[t] != kKeep) continue;
    int conflicts = 0, agreements = 0;
    for (int f = 0; f < 4; ++f) {
      if (links.neighbor[4 * t + f] == kNoNeighbor) continue;
      (links.conflict[4 * t + f] ? conflicts : agreements) += 1;
    }
    if (conflicts > agreements) state[t] = kInverted;
  }
  for (size_t h = 0; h < 4 * n; ++h) {
    uint32_t other = links.neighbor[h];
    if (other == kNoNeighbor || state[h / 4] != kKeep || state[handle_tet(other)] != kKeep) continue;
    if (links.conflict[h])
      throw Error(mesh.source + ": tets " + std::to_string(h / 4) + " and " +
                  std::to_string(handle_tet(other)) +
                  " lie on the same side of their shared face: the mesh is folded "
                  "(inverted tets that cannot be told from their neighbours)");
  }
}

// Keeps the tets marked kKeep, renumbers them and their links.
void compact(TetMesh& mesh, const std::vector<uint8_t>& state, const Links& links, Connectivity& conn) {
  const size_t n = mesh.tet_count();
  std::vector<uint32_t> new_index(n, kNoNeighbor);
  uint32_t kept = 0;
  for (size_t t = 0; t < n; ++t)
    if (state[t] == kKeep) new_index[t] = kept++;
  conn.neighbor.assign(4 * size_t(kept), kNoNeighbor);
  for (size_t t = 0; t < n; ++t) {
    if (state[t] != kKeep) continue;
    uint32_t nt = new_index[t];
    std::copy_n(&mesh.tets[4 * t], 4, &mesh.tets[4 * size_t(nt)]);
    if (!mesh.cell_scalar.empty()) mesh.cell_scalar[nt] = mesh.cell_scalar[t];
    if (!mesh.tet_cell.empty()) mesh.tet_cell[nt] = mesh.tet_cell[t];
    for (int f = 0; f < 4; ++f) {
      uint32_t other = links.neighbor[4 * t + f];
      if (other != kNoNeighbor && state[handle_tet(other)] == kKeep)
        conn.neighbor[face_handle(nt, f)] = face_handle(new_index[handle_tet(other)], handle_face(other));
    }
  }
  mesh.tets.resize(4 * size_t(kept));
  mesh.tets.shrink_to_fit();
  if (!mesh.cell_scalar.empty()) mesh.cell_scalar.resize(kept);
  if (!mesh.tet_cell.empty()) mesh.tet_cell.resize(kept);
  for (uint32_t h = 0; h < conn.neighbor.size(); ++h)
    if (conn.neighbor[h] == kNoNeighbor) conn.boundary_faces.push_back(h);
}

void report_dropped(const TetMesh& mesh, const std::vector<uint8_t>& state, Connectivity& conn) {
  auto first = [&](uint8_t which) {
    return size_t(std::find(state.begin(), state.end(), which) - state.begin());
  };
  conn.dropped_degenerate = size_t(std::count(state.begin(), state.end(), uint8_t(kFlat)));
  conn.dropped_inverted = size_t(std::count(state.begin(), state.end(), uint8_t(kInverted)));
  if (conn.dropped_degenerate)
    conn.warnings.push_back(mesh.source + ": dropped " + std::to_string(conn.dropped_degenerate) +
                            " degenerate (zero-volume) tets; the first is tet " +
                            std::to_string(first(kFlat)));
  if (conn.dropped_inverted)
    conn.warnings.push_back(mesh.source + ": dropped " + std::to_string(conn.dropped_inverted) +
                            " inverted tets (folded over their neighbours); the first is tet " +
                            std::to_string(first(kInverted)));
  // Dropping a few bad cells is repair; dropping many hides a broken mesh.
  if (conn.dropped_inverted > std::max<uint64_t>(1, state.size() / 100))
    throw Error(mesh.source + ": " + std::to_string(conn.dropped_inverted) +
                " inverted tets (folded over their neighbours): the mesh is not a valid tessellation");
  if (conn.dropped_degenerate + conn.dropped_inverted == state.size())
    throw Error(mesh.source + ": no tetrahedron with non-zero volume");
}

uint32_t find_root(std::vector<uint32_t>& parent, uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];  // path halving
    x = parent[x];
  }
  return x;
}

uint64_t count_components(const Connectivity& conn, size_t tets) {
  std::vector<uint32_t> parent(tets);
  std::iota(parent.begin(), parent.end(), 0u);
  for (uint32_t h = 0; h < conn.neighbor.size(); ++h) {
    uint32_t other = conn.neighbor[h];
    if (other == kNoNeighbor || other < h) continue;
    uint32_t a = find_root(parent, handle_tet(h)), b = find_root(parent, handle_tet(other));
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
  uint64_t roots = 0;
  for (uint32_t t = 0; t < tets; ++t) roots += parent[t] == t;
  return roots;
}

}  // namespace

Connectivity build_connectivity(TetMesh& mesh) {
  if (mesh.tet_count() >= (1u << 30))
    throw Error(mesh.source + ": too many tets (" + std::to_string(mesh.tet_count()) +
                "); at most 2^30 are supported");
  Connectivity conn;
  conn.input_tets = mesh.tet_count();
  std::vector<uint8_t> state = orient_tets(mesh, conn);
  Links links;
  match_faces(mesh, state, links);
  conn.triangles = links.triangles.load();
  conn.input_boundary = links.boundary.load();
  if (links.non_manifold.load())
    conn.warnings.push_back(mesh.source + ": " + std::to_string(links.non_manifold.load()) +
                            " non-manifold faces (triangles of three or more tets: the mesh overlaps itself "
                            "there) are treated as boundary; the first: " + links.first_non_manifold);
  drop_inverted(mesh, links, state);
  report_dropped(mesh, state, conn);
  compact(mesh, state, links, conn);
  conn.components = count_components(conn, mesh.tet_count());
  return conn;
}

}  // namespace tetcast
