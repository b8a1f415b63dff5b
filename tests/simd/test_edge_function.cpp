// The point-in-triangle test must claim every point of a triangulated
// region exactly once, points on shared edges and vertices included.
#include <random>

#include "simd/edge_function.hpp"
#include "test_util.hpp"

namespace tetcast::simd {
namespace {

// A triangulated square [0,n]^2: grid points, diagonals alternating, and
// interior points optionally jittered. All triangles counter-clockwise in
// the (x, y) plane, so an inside point has side() == +1.
struct Triangulation {
  std::vector<double> x, y;
  std::vector<uint32_t> tri;  // 3 per triangle
};

Triangulation make_triangulation(int n, double jitter, uint32_t seed) {
  Triangulation t;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      bool interior = i > 0 && j > 0 && i < n && j < n;
      t.x.push_back(i + (interior ? u(rng) : 0));
      t.y.push_back(j + (interior ? u(rng) : 0));
    }
  auto id = [&](int i, int j) { return uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      uint32_t a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if ((i + j) % 2 == 0) t.tri.insert(t.tri.end(), {a, b, c, a, c, d});
      else t.tri.insert(t.tri.end(), {a, b, d, b, c, d});
    }
  return t;
}

int claims(const Triangulation& t, double px, double py) {
  int count = 0;
  for (size_t k = 0; k < t.tri.size(); k += 3) {
    TriangleTest test = triangle_test(t.x.data(), t.y.data(), t.tri[k], t.tri[k + 1], t.tri[k + 2], px, py);
    EXPECT_NE(test.side(), -1) << "clockwise claim at " << px << "," << py;
    count += test.side() == 1;
  }
  return count;
}

bool strictly_inside_square(double px, double py, int n) {
  return px > 0 && py > 0 && px < n && py < n;
}

TEST(EdgeFunction, EveryLatticePointAndEdgeMidpointClaimedOnce) {
  const int n = 6;
  Triangulation t = make_triangulation(n, 0.0, 1);
  // Vertices, edge midpoints, cell centres (on the diagonals): all exact.
  for (int j = 1; j < 2 * n; ++j)
    for (int i = 1; i < 2 * n; ++i) EXPECT_EQ(claims(t, 0.5 * i, 0.5 * j), 1) << i << "," << j;
}

TEST(EdgeFunction, JitteredVerticesAndPointsOnEdgesClaimedOnce) {
  const int n = 8;
  Triangulation t = make_triangulation(n, 0.3, 7);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  // Every interior vertex exactly.
  for (size_t v = 0; v < t.x.size(); ++v)
    if (strictly_inside_square(t.x[v], t.y[v], n)) EXPECT_EQ(claims(t, t.x[v], t.y[v]), 1) << "vertex " << v;
  // Points on (or within rounding of) every edge of every triangle.
  for (size_t k = 0; k < t.tri.size(); k += 3)
    for (int e = 0; e < 3; ++e) {
      uint32_t a = t.tri[k + e], b = t.tri[k + (e + 1) % 3];
      for (int r = 0; r < 20; ++r) {
        double s = u(rng);
        double px = t.x[a] + s * (t.x[b] - t.x[a]), py = t.y[a] + s * (t.y[b] - t.y[a]);
        if (strictly_inside_square(px, py, n)) EXPECT_EQ(claims(t, px, py), 1) << px << "," << py;
      }
    }
}

TEST(EdgeFunction, RandomPointsClaimedOnce) {
  const int n = 5;
  Triangulation t = make_triangulation(n, 0.25, 11);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.001, n - 0.001);
  for (int r = 0; r < 20000; ++r) {
    double px = u(rng), py = u(rng);
    EXPECT_EQ(claims(t, px, py), 1) << px << "," << py;
  }
}

TEST(EdgeFunction, OppositeDirectionsGiveOppositeBits) {
  std::vector<double> x{0.1, 3.7, -2.2}, y{0.3, -1.9, 5.5};
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-5, 5);
  for (int r = 0; r < 1000; ++r) {
    double px = u(rng), py = u(rng);
    for (uint32_t a = 0; a < 3; ++a)
      for (uint32_t b = 0; b < 3; ++b) {
        if (a == b) continue;
        EdgeTest ab = directed_edge(x.data(), y.data(), a, b, px, py);
        EdgeTest ba = directed_edge(x.data(), y.data(), b, a, px, py);
        EXPECT_EQ(ab.value, -ba.value);
        EXPECT_EQ(ab.sign, -ba.sign);
        EXPECT_NE(ab.sign, 0);
      }
  }
}

TEST(EdgeFunction, ZeroLengthEdgeIsNeverInside) {
  // Triangle with two vertices projecting to the same point: edge-on.
  std::vector<double> x{0, 0, 2}, y{0, 0, 1};
  TriangleTest t = triangle_test(x.data(), y.data(), 0, 1, 2, 0, 0);
  EXPECT_EQ(t.side(), 0);
  t = triangle_test(x.data(), y.data(), 0, 1, 2, 1, 0.5);
  EXPECT_EQ(t.side(), 0);
}

TEST(EdgeFunction, InterpolationIsExactAtVerticesAndLinear) {
  std::vector<double> x{0, 4, 1}, y{0, 1, 3};
  auto f = [](double px, double py) { return 2 * px - 3 * py + 1; };
  for (auto [px, py] : {std::pair{0.0, 0.0}, {4.0, 1.0}, {1.0, 3.0}, {1.5, 1.2}, {2.0, 0.5}}) {
    TriangleTest t = triangle_test(x.data(), y.data(), 0, 1, 2, px, py);
    EXPECT_NEAR(t.interpolate(f(0, 0), f(4, 1), f(1, 3)), f(px, py), 1e-12);
  }
}

}  // namespace
}  // namespace tetcast::simd
