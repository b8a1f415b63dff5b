#include "connectivity/connectivity.hpp"

#include <algorithm>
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

// Orients tets positively and removes flat ones. Returns counts.
void orient_and_compact(TetMesh& mesh, Connectivity& conn) {
  const size_t n = mesh.tet_count();
  std::vector<uint8_t> state(n);  // 0 keep, 1 flip, 2 drop
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](auto range) {
    for (size_t t = range.begin(); t != range.end(); ++t) {
      TetShape shape = tet_shape(mesh, &mesh.tets[4 * t]);
      if (!(std::abs(shape.volume6) > kDegenerateRelativeVolume * shape.scale3))
        state[t] = 2;
      else
        state[t] = shape.volume6 < 0 ? 1 : 0;
    }
  });
  size_t kept = 0;
  size_t first_dropped = n;
  for (size_t t = 0; t < n; ++t) {
    if (state[t] == 2) {
      if (first_dropped == n) first_dropped = t;
      ++conn.dropped_degenerate;
      continue;
    }
    uint32_t* dst = &mesh.tets[4 * kept];
    std::copy_n(&mesh.tets[4 * t], 4, dst);
    if (state[t] == 1) {
      std::swap(dst[2], dst[3]);
      ++conn.reoriented;
    }
    ++kept;
  }
  mesh.tets.resize(4 * kept);
  if (conn.dropped_degenerate) {
    std::ostringstream msg;
    msg << mesh.source << ": dropped " << conn.dropped_degenerate
        << " degenerate (zero-volume) tets, the first is tet " << first_dropped;
    conn.warnings.push_back(msg.str());
  }
  if (kept == 0) throw Error(mesh.source + ": no tetrahedron with non-zero volume");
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
  for (size_t t = 0; t < n; ++t)
    for (int f = 0; f < 4; ++f) {
      uint32_t s[3];
      sorted_face(t, f, s);
      ++b.offset[s[0] + 1];
    }
  std::partial_sum(b.offset.begin(), b.offset.end(), b.offset.begin());
  std::vector<uint32_t> cursor(b.offset.begin(), b.offset.end() - 1);
  b.faces.resize(4 * n);
  for (size_t t = 0; t < n; ++t)
    for (int f = 0; f < 4; ++f) {
      uint32_t s[3];
      sorted_face(t, f, s);
      b.faces[cursor[s[0]]++] = {s[1], s[2], face_handle(uint32_t(t), f)};
    }
  return b;
}

std::string face_text(uint32_t a, uint32_t b, uint32_t c) {
  return "points " + std::to_string(a) + ", " + std::to_string(b) + ", " + std::to_string(c);
}

// Matches the faces of one bucket. Returns an error message, or "".
std::string match_bucket(const TetMesh& mesh, uint32_t low, BucketFace* begin, BucketFace* end,
                         Connectivity& conn, std::atomic<uint64_t>& boundary_count,
                         std::atomic<uint64_t>& triangle_count) {
  std::sort(begin, end, [](const BucketFace& a, const BucketFace& b) {
    return a.mid != b.mid ? a.mid < b.mid : a.high != b.high ? a.high < b.high : a.handle < b.handle;
  });
  uint64_t boundary = 0, triangles = 0;
  for (BucketFace* run = begin; run != end;) {
    BucketFace* stop = run + 1;
    while (stop != end && stop->mid == run->mid && stop->high == run->high) ++stop;
    ++triangles;
    const size_t count = size_t(stop - run);
    if (count == 1) {
      ++boundary;
    } else if (count == 2) {
      auto parity = [&](uint32_t h) {
        const uint32_t* v = &mesh.tets[4 * handle_tet(h)];
        const int* fv = kFaceVertices[handle_face(h)];
        return even_order(v[fv[0]], v[fv[1]], v[fv[2]]);
      };
      if (parity(run[0].handle) == parity(run[1].handle))
        return mesh.source + ": tets " + std::to_string(handle_tet(run[0].handle)) + " and " +
               std::to_string(handle_tet(run[1].handle)) +
               " (after dropping degenerate tets) lie on the same side of their shared face (" +
               face_text(low, run->mid, run->high) + "): an inverted or folded tet";
      conn.neighbor[run[0].handle] = run[1].handle;
      conn.neighbor[run[1].handle] = run[0].handle;
    } else {
      std::string tets;
      for (BucketFace* f = run; f != stop; ++f)
        tets += (f == run ? "" : ", ") + std::to_string(handle_tet(f->handle));
      return mesh.source + ": non-manifold face: the triangle (" +
             face_text(low, run->mid, run->high) + ") is shared by " + std::to_string(count) +
             " tets (" + tets + ")";
    }
    run = stop;
  }
  boundary_count += boundary;
  triangle_count += triangles;
  return "";
}

void link_faces(const TetMesh& mesh, Connectivity& conn) {
  FaceBuckets b = bucket_faces(mesh);
  conn.neighbor.assign(4 * mesh.tet_count(), kNoNeighbor);
  std::atomic<uint64_t> boundary{0}, triangles{0};
  const uint32_t points = uint32_t(mesh.point_count());
  std::atomic<uint32_t> first_bad{points};
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, points, 1024), [&](auto range) {
    for (uint32_t v = range.begin(); v != range.end(); ++v) {
      std::string err = match_bucket(mesh, v, &b.faces[b.offset[v]], &b.faces[b.offset[v + 1]],
                                     conn, boundary, triangles);
      if (!err.empty()) {
        uint32_t cur = first_bad.load();
        while (v < cur && !first_bad.compare_exchange_weak(cur, v)) {
        }
      }
    }
  });
  if (first_bad.load() < points) {
    // Report the lowest bad bucket so the message does not depend on threads.
    uint32_t v = first_bad.load();
    std::atomic<uint64_t> ignore{0};
    throw Error(match_bucket(mesh, v, &b.faces[b.offset[v]], &b.faces[b.offset[v + 1]], conn,
                             ignore, ignore));
  }
  conn.triangles = triangles.load();
  conn.boundary_faces.reserve(boundary.load());
  for (uint32_t h = 0; h < conn.neighbor.size(); ++h)
    if (conn.neighbor[h] == kNoNeighbor) conn.boundary_faces.push_back(h);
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
  orient_and_compact(mesh, conn);
  link_faces(mesh, conn);
  conn.components = count_components(conn, mesh.tet_count());
  return conn;
}

}  // namespace tetcast
