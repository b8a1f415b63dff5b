// The packet point-in-triangle test written with Google Highway, for one
// comparison only: against tetcast's own vector wrappers (simd/vec.hpp)
// in BM_highway_point_in_triangle (bench_packets.cpp). The same algorithm
// as simd/kernels_impl.hpp: canonical edges, the float error bound, exact
// signs and the tie rule for the unsure lanes. Built only when Highway is
// found (Debian libhwy-dev); Highway's own dynamic dispatch compiles it
// for SSE4, AVX2 and AVX-512 with target attributes.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "highway_edge_test.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "highway_edge_test.hpp"
#include "simd/exact_sum.hpp"

HWY_BEFORE_NAMESPACE();
namespace tetcast::bench::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

inline int exact_sign(float ax, float ay, float bx, float by, float px, float py) {
  const int s = simd::exact::float_edge_sign(ax, ay, bx, by, px, py);
  return s != 0 ? s : simd::exact::tie_sign(ax, ay, bx, by);
}

void PointsInTriangle(const float* HWY_RESTRICT sx, const float* HWY_RESTRICT sy, uint32_t u,
                      uint32_t v, uint32_t w, const float* HWY_RESTRICT px,
                      const float* HWY_RESTRICT py, uint32_t n, uint8_t* HWY_RESTRICT inside) {
  const hn::ScalableTag<float> d;
  const size_t lanes = hn::Lanes(d);
  const uint32_t ids[3] = {u, v, w};
  float lx[3], ly[3], hx[3], hy[3];
  bool flip[3];
  for (int k = 0; k < 3; ++k) {
    const uint32_t a = ids[k], b = ids[k == 2 ? 0 : k + 1];
    flip[k] = a > b;
    const uint32_t lo = flip[k] ? b : a, hi = flip[k] ? a : b;
    lx[k] = sx[lo], ly[k] = sy[lo], hx[k] = sx[hi], hy[k] = sy[hi];
  }
  HWY_ALIGN float xs[hn::MaxLanes(d)], ys[hn::MaxLanes(d)];
  HWY_ALIGN int32_t pos_l[hn::MaxLanes(d)], neg_l[hn::MaxLanes(d)];
  const hn::RebindToSigned<decltype(d)> di;
  for (uint32_t first = 0; first < n; first += uint32_t(lanes)) {
    const uint32_t count = uint32_t(n - first < lanes ? n - first : lanes);
    hn::Vec<decltype(d)> x, y;
    if (count == lanes) {
      x = hn::LoadU(d, px + first);
      y = hn::LoadU(d, py + first);
    } else {
      for (size_t k = 0; k < lanes; ++k) xs[k] = ys[k] = 0;
      for (uint32_t k = 0; k < count; ++k) xs[k] = px[first + k], ys[k] = py[first + k];
      x = hn::Load(d, xs);
      y = hn::Load(d, ys);
    }
    auto all_negative = hn::FirstN(d, count);
    for (int k = 0; k < 3; ++k) {
      const auto left = hn::Mul(hn::Set(d, hx[k] - lx[k]), hn::Sub(y, hn::Set(d, ly[k])));
      const auto right = hn::Mul(hn::Set(d, hy[k] - ly[k]), hn::Sub(x, hn::Set(d, lx[k])));
      const auto e = hn::Sub(left, right);
      const auto bound = hn::Mul(hn::Set(d, 1.8e-7f), hn::Add(hn::Abs(left), hn::Abs(right)));
      auto pos = hn::Gt(e, bound), neg = hn::Lt(e, hn::Neg(bound));
      const auto unsure = hn::Not(hn::Or(pos, neg));
      if (!hn::AllFalse(d, unsure)) {
        hn::Store(hn::VecFromMask(di, hn::RebindMask(di, pos)), di, pos_l);
        hn::Store(hn::VecFromMask(di, hn::RebindMask(di, neg)), di, neg_l);
        for (uint32_t j = 0; j < count; ++j) {
          if (pos_l[j] || neg_l[j]) continue;
          const int s = exact_sign(lx[k], ly[k], hx[k], hy[k], px[first + j], py[first + j]);
          pos_l[j] = s > 0 ? -1 : 0;
          neg_l[j] = s < 0 ? -1 : 0;
        }
        pos = hn::RebindMask(d, hn::MaskFromVec(hn::Load(di, pos_l)));
        neg = hn::RebindMask(d, hn::MaskFromVec(hn::Load(di, neg_l)));
      }
      all_negative = hn::And(all_negative, flip[k] ? pos : neg);
    }
    uint8_t bits[8] = {};
    hn::StoreMaskBits(d, all_negative, bits);
    for (uint32_t j = 0; j < count; ++j) inside[first + j] = (bits[j / 8] >> (j % 8)) & 1;
  }
}

}  // namespace tetcast::bench::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace tetcast::bench {
HWY_EXPORT(PointsInTriangle);

bool highway_select(const char* isa) {
  const std::string name = isa;
  const int64_t target = name == "sse4" ? HWY_SSE4 : name == "avx2" ? HWY_AVX2 : HWY_AVX3;
  hwy::SetSupportedTargetsForTest(0);  // the CPU's own set again
  if (!(hwy::SupportedTargets() & target)) return false;
  hwy::SetSupportedTargetsForTest(target);
  return true;
}

void highway_points_in_triangle(const float* sx, const float* sy, uint32_t u, uint32_t v, uint32_t w,
                                const float* px, const float* py, uint32_t n, uint8_t* inside) {
  HWY_DYNAMIC_DISPATCH(PointsInTriangle)(sx, sy, u, v, w, px, py, n, inside);
}
}  // namespace tetcast::bench
#endif
