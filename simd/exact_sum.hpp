#pragma once
// Exact signs for the edge tests, shared by the scalar path
// (edge_function.hpp) and every per-instruction-set kernel file: the
// functions are `static`, so each file keeps its own copy, compiled with
// its own flags (nothing for the linker to merge across instruction sets).

namespace tetcast::simd::exact {

// Sign of the exact sum of n doubles (n <= 16), by growing a
// non-overlapping expansion with error-free additions (Shewchuk's
// Grow-Expansion with zero elimination): the sign of the largest
// component is the sign of the sum.
static inline int sum_sign(const double* terms, int n) {
  double h[16];
  int m = 0;
  for (int i = 0; i < n; ++i) {
    double q = terms[i];
    int k = 0;
    for (int j = 0; j < m; ++j) {
      const double sum = q + h[j], bv = sum - q, av = sum - bv;
      const double err = (q - av) + (h[j] - bv);
      q = sum;
      if (err != 0) h[k++] = err;
    }
    h[k++] = q;
    m = k;
  }
  for (int j = m - 1; j >= 0; --j)
    if (h[j] != 0) return h[j] > 0 ? 1 : -1;
  return 0;
}

// Exact sign of (bx - ax)(py - ay) - (by - ay)(px - ax) for float inputs:
// its six products of floats are exact in double, so only the sum needs
// care.
static inline int float_edge_sign(float ax, float ay, float bx, float by, float px, float py) {
  const double terms[6] = {double(bx) * py, -double(bx) * ay, -double(ax) * py,
                           -double(by) * px, double(by) * ax, double(ay) * px};
  return sum_sign(terms, 6);
}

// The tie rule for an exact zero: p as if moved by (eps, eps^2), i.e.
// sign(ay - by), else sign(bx - ax); 0 for an edge of zero length.
template <class T>
static inline int tie_sign(T ax, T ay, T bx, T by) {
  if (ay != by) return ay > by ? 1 : -1;
  if (ax != bx) return bx > ax ? 1 : -1;
  return 0;
}

}  // namespace tetcast::simd::exact
