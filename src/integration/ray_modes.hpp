#pragma once
// The ray modes: one policy type per blend mode (and, for the composite
// blend, per integrator), which the scalar walks are templated on
// (traversal/walk.hpp, traversal/world_walk.cpp; the packet kernels have
// their own in simd/kernels_impl.hpp). A mode keeps its State along a
// ray, takes the ray's segments front to back (add: false once the ray is
// done) and turns the state into the pixel (end).
//
// Adding a mode: its enum value and name (tetcast/integrator.hpp,
// integrator.cpp), a policy here and its case in with_ray_mode, the same
// in the packet kernels, and the reference's version (verify/brute_force).
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "integration/integrator.hpp"

namespace tetcast {

// A segment in world terms: scalars at its ends, its length, and its ends'
// screen Z (for the output depth).
struct RaySegmentTerms {
  double s_front, s_back, length, z_front, z_back;
};

struct RayEnd {
  RayColor color;  // premultiplied
  double depth_z = std::numeric_limits<double>::infinity();
};

namespace ray_modes {

inline constexpr double kNever = std::numeric_limits<double>::infinity();

// Emission-absorption front to back with early termination; the depth is
// where the opacity first reaches depth_opacity.
template <Integrator I>
struct Composite {
  static constexpr BlendMode kBlend = BlendMode::composite;
  // The ray's state is a colour, so the near zone can hand it over to the
  // packet walk (RayStart::handover).
  static constexpr bool kHandsOver = true;
  struct State {
    RayColor color;
    double depth_z = kNever;
  };
  static bool add(const RayParams& p, double depth_opacity, State& st, const RaySegmentTerms& seg) {
    if constexpr (I == Integrator::paper) {
      ColorAttenuation f = p.transfer->at(seg.s_front), b = p.transfer->at(seg.s_back);
      f.a *= p.inv_unit;
      b.a *= p.inv_unit;
      integrate_paper(f, b, seg.length, st.color);
    } else {
      integrate_exact(*p.transfer, seg.s_front, seg.s_back, seg.length, p.inv_unit, st.color);
    }
    if (st.color.a >= depth_opacity && st.depth_z == kNever) st.depth_z = seg.z_back;
    return st.color.a < p.max_alpha;
  }
  static RayEnd end(const RayParams&, double, const State& st) { return {st.color, st.depth_z}; }
};

// The scalar's extreme along the ray lies at a segment's end (linear in
// each tet); the depth is where it lies, when its opacity reaches
// depth_opacity.
template <bool kMax>
struct Extreme {
  static constexpr BlendMode kBlend = kMax ? BlendMode::maximum : BlendMode::minimum;
  static constexpr bool kHandsOver = false;
  struct State {
    bool any = false;
    double s = 0, z = kNever;
  };
  static bool beyond(double a, double b) { return kMax ? a > b : a < b; }
  static bool add(const RayParams&, double, State& st, const RaySegmentTerms& seg) {
    const bool front = !beyond(seg.s_back, seg.s_front);
    const double s = front ? seg.s_front : seg.s_back;
    if (!st.any || beyond(s, st.s)) {
      st.any = true;
      st.s = s;
      st.z = front ? seg.z_front : seg.z_back;
    }
    return true;
  }
  static RayEnd end(const RayParams& p, double depth_opacity, const State& st) {
    if (!st.any) return {};
    const RayColor c = value_color(*p.transfer, st.s);
    return {c, c.a >= depth_opacity ? st.z : kNever};
  }
};

// The length-weighted mean of the scalar (exact: the mean of a linear
// function over a segment is its ends' mean); the depth is where the ray
// enters the mesh, when the mean's opacity reaches depth_opacity.
struct Average {
  static constexpr BlendMode kBlend = BlendMode::average;
  static constexpr bool kHandsOver = false;
  struct State {
    double sum = 0, length = 0, z = kNever;
  };
  static bool add(const RayParams&, double, State& st, const RaySegmentTerms& seg) {
    st.sum += 0.5 * (seg.s_front + seg.s_back) * seg.length;
    st.length += seg.length;
    st.z = std::min(st.z, seg.z_front);
    return true;
  }
  static RayEnd end(const RayParams& p, double depth_opacity, const State& st) {
    if (!(st.length > 0)) return {};
    const RayColor c = value_color(*p.transfer, st.sum / st.length);
    return {c, c.a >= depth_opacity ? st.z : kNever};
  }
};

// Emission and optical depth summed without occlusion, each clamped at 1
// (the colour never exceeds the opacity: colours are at most 1); the depth
// is where the optical depth first reaches depth_opacity.
struct Additive {
  static constexpr BlendMode kBlend = BlendMode::additive;
  static constexpr bool kHandsOver = false;
  struct State {
    AdditiveSum sum;
    double depth_z = kNever;
  };
  static bool add(const RayParams& p, double depth_opacity, State& st, const RaySegmentTerms& seg) {
    integrate_additive(*p.transfer, seg.s_front, seg.s_back, seg.length, p.inv_unit, st.sum);
    if (st.sum.depth >= depth_opacity && st.depth_z == kNever) st.depth_z = seg.z_back;
    return true;
  }
  static RayEnd end(const RayParams&, double, const State& st) {
    const AdditiveSum& s = st.sum;
    return {{std::min(s.r, 1.0), std::min(s.g, 1.0), std::min(s.b, 1.0), std::min(s.depth, 1.0)},
            st.depth_z};
  }
};

}  // namespace ray_modes

// Calls f(Mode{}) with the policy of params' blend mode and integrator:
// one branch per call, so a walk templated on the mode has none per
// segment.
template <class F>
decltype(auto) with_ray_mode(const RayParams& params, F&& f) {
  using namespace ray_modes;
  switch (params.blend) {
    case BlendMode::maximum: return f(Extreme<true>{});
    case BlendMode::minimum: return f(Extreme<false>{});
    case BlendMode::average: return f(Average{});
    case BlendMode::additive: return f(Additive{});
    case BlendMode::composite: break;
  }
  if (params.integrator == Integrator::paper) return f(Composite<Integrator::paper>{});
  return f(Composite<Integrator::exact>{});
}

}  // namespace tetcast
