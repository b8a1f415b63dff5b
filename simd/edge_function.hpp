#pragma once
// The scalar reference kernel of tetcast: the 2D edge function and the
// point-in-triangle test built from it, in screen space (pixel units).
//
// Why rays are never lost: for a pixel centre p and a directed edge a->b,
// E = (b-a) x (p-a) says on which side of the edge p lies. Two rules make
// the test consistent on every shared edge:
//  1. An edge is always evaluated from its lower-numbered vertex to its
//     higher one, and negated for the other direction, so the triangles on
//     both sides of an edge see bitwise-opposite values.
//  2. An exact zero (p on the edge line) is decided as if p were moved by
//     (eps, eps^2) for an infinitesimal eps: sign = sign(a.y - b.y), or
//     sign(b.x - a.x) for a horizontal edge. This rule is exact and
//     antisymmetric, so p is claimed by exactly one side (a top-left rule).
// An edge whose endpoints project to the same point gets sign 0: faces
// containing it are seen edge-on and are never crossed.
//  3. Signs are exact for the given coordinates, not those of the rounded
//     expression: where the rounding error bound cannot rule out the other
//     sign, the sign is computed exactly. Rounded signs can form patterns
//     that no real point has (near a vertex, or where two projected points
//     almost coincide, as along a diagonal of a grid), and then no exit
//     face passes; exact signs always describe a real configuration, in
//     which the walk finds exactly one exit.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "simd/exact_sum.hpp"

namespace tetcast::simd {

struct EdgeTest {
  double value;  // twice the signed area of (a, b, p)
  int sign;      // +1 or -1 (0 only for an edge of zero projected length)
};

inline double edge_value(double ax, double ay, double bx, double by, double px, double py) {
  return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
}

// Exact sign of (bx - ax)(py - ay) - (by - ay)(px - ax): six products,
// each split into its rounded value and its exact error (fma).
inline int exact_edge_sign(double ax, double ay, double bx, double by, double px, double py) {
  const double f[6][2] = {{bx, py}, {-bx, ay}, {-ax, py}, {-by, px}, {by, ax}, {ay, px}};
  double terms[12];
  for (int k = 0; k < 6; ++k) {
    const double prod = f[k][0] * f[k][1];
    terms[2 * k] = prod;
    terms[2 * k + 1] = std::fma(f[k][0], f[k][1], -prod);
  }
  return exact::sum_sign(terms, 12);
}

inline int tie_sign(double ax, double ay, double bx, double by) { return exact::tie_sign(ax, ay, bx, by); }

// Edge a->b of points ia, ib (indices into the screen arrays x, y).
inline EdgeTest directed_edge(const double* x, const double* y, uint32_t ia, uint32_t ib,
                              double px, double py) {
  const bool flip = ia > ib;
  const uint32_t lo = flip ? ib : ia, hi = flip ? ia : ib;
  const double ax = x[lo], ay = y[lo], bx = x[hi], by = y[hi];
  const double left = (bx - ax) * (py - ay), right = (by - ay) * (px - ax);
  const double v = left - right;
  // Shewchuk's bound for this expression (3 + 16u)u (|left| + |right|).
  const double bound = 3.3306690738754716e-16 * (std::abs(left) + std::abs(right));
  int s = v > bound ? 1 : v < -bound ? -1 : exact_edge_sign(ax, ay, bx, by, px, py);
  if (s == 0) s = tie_sign(ax, ay, bx, by);
  return flip ? EdgeTest{-v, -s} : EdgeTest{v, s};
}

// The three edge tests of triangle (u, v, w) at p, in the order
// u->v, v->w, w->u.
struct TriangleTest {
  EdgeTest e[3];
  // +1 or -1 when p is inside with that orientation, else 0.
  int side() const {
    return (e[0].sign == e[1].sign && e[1].sign == e[2].sign) ? e[0].sign : 0;
  }
  bool on_edge() const { return e[0].value == 0 || e[1].value == 0 || e[2].value == 0; }
  // Interpolates per-vertex values at p (barycentric weights from the
  // edge values: the weight of u is the edge v->w, and so on).
  double interpolate(double fu, double fv, double fw) const {
    double sum = e[0].value + e[1].value + e[2].value;
    if (sum == 0) return (fu + fv + fw) / 3;
    return (e[1].value * fu + e[2].value * fv + e[0].value * fw) / sum;
  }
};

// True when the triangle's projected area is at rounding level for its
// size: the ray then lies in its plane and the edge values are noise, so
// they must not be used to interpolate. `x, y` are the screen arrays.
inline bool seen_edge_on(const TriangleTest& t, const double* x, const double* y, uint32_t u,
                         uint32_t v, uint32_t w) {
  double sum = t.e[0].value + t.e[1].value + t.e[2].value;
  if (!(std::abs(sum) < 1e-3)) return false;  // cheap: far from edge-on (pixel units)
  auto len2 = [&](uint32_t a, uint32_t b) {
    double dx = x[b] - x[a], dy = y[b] - y[a];
    return dx * dx + dy * dy;
  };
  double longest2 = std::max({len2(u, v), len2(v, w), len2(w, u)});
  return std::abs(sum) <= 1e-12 * longest2;
}

inline TriangleTest triangle_test(const double* x, const double* y, uint32_t u, uint32_t v,
                                  uint32_t w, double px, double py) {
  return {{directed_edge(x, y, u, v, px, py), directed_edge(x, y, v, w, px, py),
           directed_edge(x, y, w, u, px, py)}};
}

}  // namespace tetcast::simd
