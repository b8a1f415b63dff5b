#pragma once
// The ray modes: one policy type per blend mode (and, for the composite
// blend, per integrator), which the scalar walks are templated on
// (traversal/walk.hpp, traversal/world_walk.cpp; the packet kernels have
// their own in simd/tile_walker-inl.hpp). A mode keeps its State along a
// ray, takes the ray's segments front to back (add: false once the ray is
// done) and turns the state into the pixel (end).
//
// Adding a mode: its enum value and name (tetcast/integrator.hpp,
// integrator.cpp), a policy here and its case in with_ray_mode, the same
// in the packet kernels, and the reference's version (verify/brute_force).
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

#include "integration/integrator.hpp"
#include "integration/shading.hpp"

namespace tetcast {

// A segment in world terms: scalars at its ends, its length, and its ends'
// screen Z (for the output depth; perspective: Z = -1/h with h linear
// along the ray, view/view_transform.hpp). The shaded modes also read
// where it lies: its tet, and its ends as world distances along the ray
// (set only for them: the others leave line null).
struct RaySegmentTerms {
  double s_front, s_back, length, z_front, z_back;
  bool perspective = false;
  uint32_t tet = 0;
  double t_front = 0, t_back = 0;
  const RayLine* line = nullptr;
  // The world point a fraction u of the way along the segment (the scalar
  // is linear in it).
  glm::dvec3 point_at(double u) const { return line->at(t_front + u * (t_back - t_front)); }
  // Screen Z a fraction u of the way along the segment.
  double z_at(double u) const {
    if (!perspective) return z_front + u * (z_back - z_front);
    const double h = -1 / z_front + u * (1 / z_front - 1 / z_back);
    return -1 / h;
  }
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
  static constexpr bool kShaded = false;
  struct State {
    RayColor color;
    double depth_z = kNever;
  };
  // The segment composited behind `color`, attenuation divided by the
  // unit distance (inv_unit).
  static void integrate(const RayParams& p, double inv_unit, const RaySegmentTerms& seg, RayColor& color) {
    if constexpr (I == Integrator::paper) {
      ColorAttenuation f = p.transfer->at(seg.s_front), b = p.transfer->at(seg.s_back);
      f.a *= inv_unit;
      b.a *= inv_unit;
      integrate_paper(f, b, seg.length, color);
    } else {
      integrate_exact(*p.transfer, seg.s_front, seg.s_back, seg.length, inv_unit, color);
    }
  }
  static bool add(const RayParams& p, double depth_opacity, State& st, const RaySegmentTerms& seg) {
    integrate(p, p.inv_unit, seg, st.color);
    return after(p, depth_opacity, st, seg);
  }
  // The depth and early termination after a segment.
  static bool after(const RayParams& p, double depth_opacity, State& st, const RaySegmentTerms& seg) {
    if (st.color.a >= depth_opacity && st.depth_z == kNever) st.depth_z = seg.z_back;
    return st.color.a < p.max_alpha;
  }
  static RayEnd end(const RayParams&, double, const State& st) { return {st.color, st.depth_z}; }
};

// The composite blend shaded (integration/shading.hpp): the light is
// constant along a segment (taken at its midpoint), so the segment's
// premultiplied contribution d (what it added to the ray's colour) becomes
// D d_rgb + S d_a, exactly, for both integrators (they are linear in the
// emitted colour); the gradient opacity scales its attenuation.
template <Integrator I>
struct ShadedComposite {
  using Base = Composite<I>;
  static constexpr BlendMode kBlend = BlendMode::composite;
  // (The near zone casts shaded rays whole: the packet walk's lanes
  // carry no light to hand over.)
  static constexpr bool kHandsOver = false;
  static constexpr bool kShaded = true;
  using State = typename Base::State;
  static bool add(const RayParams& p, double depth_opacity, State& st, const RaySegmentTerms& seg) {
    const PointLight light = p.shading->light(seg.tet, seg.point_at(0.5), seg.line->direction);
    const RayColor before = st.color;
    Base::integrate(p, p.inv_unit * light.opacity_scale, seg, st.color);
    RayColor added{st.color.r - before.r, st.color.g - before.g, st.color.b - before.b, st.color.a - before.a};
    shade_contribution(light, added);
    st.color = {before.r + added.r, before.g + added.g, before.b + added.b, st.color.a};
    return Base::after(p, depth_opacity, st, seg);
  }
  static RayEnd end(const RayParams& p, double d, const State& st) { return Base::end(p, d, st); }
};

// The scalar's extreme along the ray lies at a segment's end (linear in
// each tet); the depth is where it lies, when its opacity reaches
// depth_opacity.
template <bool kMax>
struct Extreme {
  static constexpr BlendMode kBlend = kMax ? BlendMode::maximum : BlendMode::minimum;
  static constexpr bool kHandsOver = false;
  static constexpr bool kShaded = false;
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
  static constexpr bool kShaded = false;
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
  static constexpr bool kShaded = false;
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

// Isosurfaces during the walk, with the composite volume (kVolume) or
// alone: every crossing of every value in a segment is a root of the
// linear scalar, u = (v - s_f) / (s_b - s_f) in (0, 1] (half open, so a
// crossing on a face between two segments counts once); the volume is
// integrated piece by piece between them and each surface composited at
// its crossing. The depth is the first surface's; rays without one get
// the volume's. Shaded (kShaded), the volume is ShadedComposite's and each
// surface's colour is lit at its crossing's normal (no gradient opacity:
// that is the volume's).
template <Integrator I, bool kVolume, bool kShaded_ = false>
struct WithSurfaces {
  using Volume = std::conditional_t<kShaded_, ShadedComposite<I>, Composite<I>>;
  static constexpr BlendMode kBlend = kVolume ? BlendMode::composite : BlendMode::isosurface;
  static constexpr bool kHandsOver = false;
  static constexpr bool kShaded = kShaded_;
  struct State {
    typename Composite<I>::State volume;
    double surface_z = kNever;
  };
  static bool add(const RayParams& p, double depth_opacity, State& st, const RaySegmentTerms& seg) {
    static const IsoSurfaces kNone;
    const IsoSurfaces& iso = p.iso ? *p.iso : kNone;
    double u[kMaxCrossings];
    int order[kMaxCrossings], n = 0;
    const double ds = seg.s_back - seg.s_front;
    if (ds != 0) {
      for (size_t k = 0; k < iso.s.size() && n < kMaxCrossings; ++k) {
        const double t = (iso.s[k] - seg.s_front) / ds;
        if (t > 0 && t <= 1) {
          int at = n++;  // insertion by u: at most 16 values
          for (; at > 0 && u[at - 1] > t; --at) {
            u[at] = u[at - 1];
            order[at] = order[at - 1];
          }
          u[at] = t;
          order[at] = int(k);
        }
      }
    }
    double from = 0;
    auto volume_to = [&](double to) {
      if constexpr (!kVolume) return true;
      if (to <= from) return true;
      RaySegmentTerms piece = seg;
      piece.s_front = seg.s_front + from * ds;
      piece.s_back = to == 1 ? seg.s_back : seg.s_front + to * ds;
      piece.length = seg.length * (to - from);
      piece.z_front = seg.z_at(from);
      piece.z_back = seg.z_at(to);
      piece.t_front = seg.t_front + from * (seg.t_back - seg.t_front);
      piece.t_back = seg.t_front + to * (seg.t_back - seg.t_front);
      return Volume::add(p, depth_opacity, st.volume, piece);
    };
    for (int c = 0; c < n; ++c) {
      if (!volume_to(u[c])) return false;
      from = u[c];
      RayColor sc = iso.color[size_t(order[c])];
      if constexpr (kShaded) {
        if (p.shading->settings().shade)
          shade_contribution(p.shading->light(seg.tet, seg.point_at(u[c]), seg.line->direction), sc);
      }
      RayColor& acc = st.volume.color;
      const double visible = 1 - acc.a;
      acc.r += visible * sc.r;
      acc.g += visible * sc.g;
      acc.b += visible * sc.b;
      acc.a += visible * sc.a;
      if (st.surface_z == kNever) st.surface_z = seg.z_at(u[c]);
      if (acc.a >= p.max_alpha) return false;
    }
    return volume_to(1);
  }
  static RayEnd end(const RayParams&, double, const State& st) {
    return {st.volume.color, st.surface_z < kNever ? st.surface_z : st.volume.depth_z};
  }
  static constexpr int kMaxCrossings = 16;
};

}  // namespace ray_modes

// The shaded modes: the composite blend and the isosurfaces (frames of
// other blends are refused shading before they get here).
template <class F>
decltype(auto) with_shaded_mode(const RayParams& params, bool surfaces, F&& f) {
  using namespace ray_modes;
  const bool paper = params.integrator == Integrator::paper;
  if (params.blend == BlendMode::isosurface) {
    if (paper) return f(WithSurfaces<Integrator::paper, false, true>{});
    return f(WithSurfaces<Integrator::exact, false, true>{});
  }
  if (surfaces) {
    if (paper) return f(WithSurfaces<Integrator::paper, true, true>{});
    return f(WithSurfaces<Integrator::exact, true, true>{});
  }
  if (paper) return f(ShadedComposite<Integrator::paper>{});
  return f(ShadedComposite<Integrator::exact>{});
}

// Calls f(Mode{}) with the policy of params' blend mode and integrator:
// one branch per call, so a walk templated on the mode has none per
// segment.
template <class F>
decltype(auto) with_ray_mode(const RayParams& params, F&& f) {
  using namespace ray_modes;
  const bool surfaces = params.iso && !params.iso->empty();
  const bool paper = params.integrator == Integrator::paper;
  if (params.shading) return with_shaded_mode(params, surfaces, std::forward<F>(f));
  if (params.blend == BlendMode::isosurface) {
    if (paper) return f(WithSurfaces<Integrator::paper, false>{});
    return f(WithSurfaces<Integrator::exact, false>{});
  }
  if (surfaces && params.blend == BlendMode::composite) {
    if (paper) return f(WithSurfaces<Integrator::paper, true>{});
    return f(WithSurfaces<Integrator::exact, true>{});
  }
  switch (params.blend) {
    case BlendMode::maximum: return f(Extreme<true>{});
    case BlendMode::minimum: return f(Extreme<false>{});
    case BlendMode::average: return f(Average{});
    case BlendMode::additive: return f(Additive{});
    case BlendMode::composite:
    case BlendMode::isosurface: break;
  }
  if (params.integrator == Integrator::paper) return f(Composite<Integrator::paper>{});
  return f(Composite<Integrator::exact>{});
}

}  // namespace tetcast
