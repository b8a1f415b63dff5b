#pragma once
// Integration of colour and opacity along one ray, segment by segment
// (front to back). A segment is the part of the ray inside one tet; its
// ends carry the normalised scalar s in [0,255] and the distance between
// them is `length` (world units).
#include "tetcast/integrator.hpp"
#include "tetcast/transfer_function.hpp"

#include <vector>

namespace tetcast {

struct IsoSurfaces;
class ShadingFrame;

// What every ray of a frame is integrated with.
struct RayParams {
  const TransferFunction* transfer = nullptr;
  Integrator integrator = Integrator::exact;  // of the composite blend
  BlendMode blend = BlendMode::composite;
  double inv_unit = 1;     // 1 / unit distance
  double max_alpha = 0.995;  // early ray termination
  const IsoSurfaces* iso = nullptr;  // null or empty: none
  const ShadingFrame* shading = nullptr;  // null: unshaded (integration/shading.hpp)
};

// Premultiplied colour and opacity accumulated so far, front to back.
struct RayColor {
  double r = 0, g = 0, b = 0, a = 0;
};

// A frame's isosurfaces: values as normalised scalars, each with its
// premultiplied colour and opacity.
struct IsoSurfaces {
  std::vector<double> s;
  std::vector<RayColor> color;
  bool empty() const { return s.empty(); }
};


// The paper's analytic formulas (bunyk97.md): colour and opacity linear
// in z between the transfer function values at the two ends; opacity
// accumulates additively and is clamped at 1.
void integrate_paper(const ColorAttenuation& front, const ColorAttenuation& back,
                     double length, RayColor& acc);

// Emission-absorption with colour and attenuation linear within a piece,
// in closed form (the model of VTK's linear ray integrator). The segment
// is split wherever s crosses a control point of the transfer function,
// so each piece is exactly linear. `inv_unit` divides attenuation.
void integrate_exact(const TransferFunction& tf, double s_front, double s_back,
                     double length, double inv_unit, RayColor& acc);

// One linear piece of the exact model: colour c_f -> c_b, attenuation
// tau_f -> tau_b over `length`. Composites behind acc.
void integrate_linear_piece(const ColorAttenuation& front, const ColorAttenuation& back,
                            double length, RayColor& acc);

// The additive blend's sums along a ray: emission \int c tau and optical
// depth \int tau, without occlusion.
struct AdditiveSum {
  double r = 0, g = 0, b = 0, depth = 0;
};

// One segment's share of them, exact for colour and attenuation linear in
// s (split at the transfer function's points, as integrate_exact).
void integrate_additive(const TransferFunction& tf, double s_front, double s_back,
                        double length, double inv_unit, AdditiveSum& acc);

// A single scalar value as a pixel (the maximum, minimum and average
// blends): premultiplied colour of the transfer function at s, opacity
// 1 - e^-a, the opacity its attenuation a gives over one unit distance.
RayColor value_color(const TransferFunction& tf, double s);

// Mean transmittance over a piece: Psi = \int_0^1 exp(-(a u + b u^2)) du
// with a = length*tau_f, b = length*(tau_b - tau_f)/2 (a >= 0, a + 2b >= 0).
double mean_transmittance(double a, double b);

namespace detail {
// The special functions behind mean_transmittance, exposed for the tests:
// erfcx(x) = e^{x^2} erfc(x) and Dawson's D(x) = e^{-x^2} \int_0^x e^{t^2} dt.
double erfcx(double x);
double dawson(double x);
}  // namespace detail

}  // namespace tetcast
