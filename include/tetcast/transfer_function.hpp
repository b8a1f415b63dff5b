#pragma once
// Piecewise-linear transfer function on the normalised scalar range [0,255],
// colour maps (built-in ParaView presets and ParaView's colour-map JSON),
// and the automatic opacity used when no transfer function is given.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tetcast/mesh.hpp"

namespace tetcast {

struct TransferPoint {
  double s;           // normalised scalar in [0,255], ascending
  double r, g, b;     // colour in [0,1]
  double a;           // attenuation (opacity per unit distance), >= 0
};

struct ColorAttenuation {
  double r, g, b, a;
};

struct ColorMap;

class TransferFunction {
 public:
  // At least two points, s ascending within [0,255]; throws Error otherwise.
  explicit TransferFunction(std::vector<TransferPoint> points,
                            std::string source = "<memory>");

  // A file chosen by its content: ParaView colour-map JSON when it starts
  // with '[' or '{' (see from_colormap; without "Points" the opacity is
  // ParaView's default, a linear ramp from 0 to 1), else text with one
  // `s r g b a` per line, `#` starting a comment.
  static TransferFunction load(const std::string& path);
  // A colour ramp (blue, cyan, green, yellow, red) with rising attenuation.
  static TransferFunction default_function();
  // The colours of `map` and its opacity points (which must be there), both
  // stretched from the colour points' range onto [0,255]. A ParaView opacity
  // o (reached over one unit distance) becomes the attenuation -ln(1 - o),
  // o capped at 0.999. Non-RGB colour spaces, midpoints/sharpness and the
  // opacity-to-attenuation curve are followed by extra points.
  static TransferFunction from_colormap(const ColorMap& map);

  // Values beyond the ends clamp to the end points.
  ColorAttenuation at(double s) const;
  const std::vector<TransferPoint>& points() const { return points_; }

 private:
  std::vector<TransferPoint> points_;
};

// How colours between control points are interpolated (ParaView's names:
// RGB, Diverging (Moreland's Msh), Lab (CIELAB), HSV (the short way round)).
enum class ColorSpace { rgb, diverging, lab, hsv };

struct ColorPoint {
  double x, r, g, b;
};

// ParaView's opacity control point: value `opacity` at x; `midpoint` and
// `sharpness` shape the curve to the next point (0.5 and 0: linear).
struct OpacityPoint {
  double x, opacity;
  double midpoint = 0.5, sharpness = 0;
};

struct ColorMap {
  std::string name;
  ColorSpace space = ColorSpace::rgb;
  std::vector<ColorPoint> colors;     // x ascending, at least 2
  std::vector<OpacityPoint> opacity;  // x ascending; empty when none given
  std::string source = "<memory>";    // for messages

  // The colour at x (clamped to the ends), interpolated in `space`.
  std::array<double, 3> color_at(double x) const;
  // The opacity at x (clamped to the ends); 0 when there are no points.
  double opacity_at(double x) const;
};

// A built-in colour map: "Cool to Warm", "Viridis (matplotlib)", "Inferno
// (matplotlib)", "Rainbow Uniform", "Black-Body Radiation", "Jet",
// "Grayscale", or the short names cool-to-warm, viridis, inferno, rainbow,
// blackbody, jet, gray (any case). ParaView's control points; viridis and
// inferno every 8th of matplotlib's 256 entries. Throws Error listing the
// names for an unknown one.
ColorMap builtin_colormap(std::string_view name);
std::vector<std::string> builtin_colormap_names();  // the full names

// ParaView's colour-map JSON: an array of presets (the first is taken) or
// one preset object, with "RGBPoints" [x r g b ...], optional "Points"
// [x opacity midpoint sharpness ...], optional "ColorSpace" and "Name".
// Throws Error naming `source` and the problem.
ColorMap parse_colormap_json(std::string_view json, const std::string& source);
ColorMap load_colormap_json(const std::string& path);
// True when the file's first non-blank byte is '[' or '{'. Like the loads,
// throws Error for a path that is not a regular file (require_regular_file).
bool is_json_file(const std::string& path);

// The automatic opacity, from the histogram of the values the rays will
// meet (docs/formats.md, "Automatic transfer function"): transparent where
// the histogram has its mass (the background or bulk value), rising
// towards the rare values of the tails, scaled so that a ray crossing
// `path_units` unit distances of typical values reaches an optical depth
// of about 1.5. The colours of `colors` spread over the 2 % to 98 %
// quantiles of the values; [0,255] is [lo, hi].
TransferFunction auto_transfer_function(std::span<const double> scalars, double lo,
                                        double hi, const ColorMap& colors,
                                        double path_units);

// ParaView's default scalar opacity unit distance: the bounding-box
// diagonal over the cube root of the number of cells (a cell's size on a
// uniform mesh); the diagonal itself when there are no cells, 1 for an
// empty box.
double default_unit_distance(const Bounds& bounds, uint64_t cells);

}  // namespace tetcast
