// Colour maps: ParaView's presets by name, ParaView's colour-map JSON, the
// colour spaces they interpolate in, and the automatic histogram opacity.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>

#include <nlohmann/json.hpp>

#include "tetcast/error.hpp"
#include "tetcast/io.hpp"
#include "tetcast/transfer_function.hpp"

namespace tetcast {
namespace {

using Rgb = std::array<double, 3>;
constexpr double kPi = std::numbers::pi;

// ------------------------------------------------------------ presets
// Control points x, r, g, b of ParaView 5.11's presets (x as ParaView has
// it; a map is stretched over the scalar range when used).
struct Preset {
  const char* name;
  const char* short_name;
  ColorSpace space;
  std::vector<ColorPoint> colors;
};

const std::vector<Preset>& presets() {
  static const std::vector<Preset> all = {
      {"Cool to Warm", "cool-to-warm", ColorSpace::diverging,
       {{0, 0.23137254902, 0.298039215686, 0.752941176471},
        {0.5, 0.865, 0.865, 0.865},
        {1, 0.705882352941, 0.0156862745098, 0.149019607843}}},
      // matplotlib's viridis and inferno: entries 0, 8, ..., 248 and 255 of
      // the 256, interpolated in RGB (the entries are close enough that the
      // colour space does not matter).
      {"Viridis (matplotlib)", "viridis", ColorSpace::rgb,
       {{0, 0.267004, 0.004874, 0.329415},        {0.031373, 0.277018, 0.050344, 0.375715},
        {0.062745, 0.282327, 0.094955, 0.417331}, {0.094118, 0.282884, 0.13592, 0.453427},
        {0.12549, 0.278826, 0.17549, 0.483397},   {0.156863, 0.270595, 0.214069, 0.507052},
        {0.188235, 0.258965, 0.251537, 0.524736}, {0.219608, 0.244972, 0.287675, 0.53726},
        {0.25098, 0.229739, 0.322361, 0.545706},  {0.282353, 0.214298, 0.355619, 0.551184},
        {0.313725, 0.19943, 0.387607, 0.554642},  {0.345098, 0.185556, 0.41857, 0.556753},
        {0.376471, 0.172719, 0.448791, 0.557885}, {0.407843, 0.160665, 0.47854, 0.558115},
        {0.439216, 0.149039, 0.508051, 0.55725},  {0.470588, 0.13777, 0.537492, 0.554906},
        {0.501961, 0.127568, 0.566949, 0.550556}, {0.533333, 0.120565, 0.596422, 0.543611},
        {0.564706, 0.120638, 0.625828, 0.533488}, {0.596078, 0.132268, 0.655014, 0.519661},
        {0.627451, 0.157851, 0.683765, 0.501686}, {0.658824, 0.196571, 0.711827, 0.479221},
        {0.690196, 0.24607, 0.73891, 0.452024},   {0.721569, 0.304148, 0.764704, 0.419943},
        {0.752941, 0.369214, 0.788888, 0.382914}, {0.784314, 0.440137, 0.811138, 0.340967},
        {0.815686, 0.515992, 0.831158, 0.294279}, {0.847059, 0.595839, 0.848717, 0.243329},
        {0.878431, 0.678489, 0.863742, 0.189503}, {0.909804, 0.762373, 0.876424, 0.137064},
        {0.941176, 0.845561, 0.887322, 0.099702}, {0.972549, 0.926106, 0.89733, 0.104071},
        {1, 0.993248, 0.906157, 0.143936}}},
      {"Inferno (matplotlib)", "inferno", ColorSpace::rgb,
       {{0, 0.001462, 0.000466, 0.013866},        {0.031373, 0.013995, 0.011225, 0.071862},
        {0.062745, 0.042253, 0.028139, 0.141141}, {0.094118, 0.081962, 0.043328, 0.215289},
        {0.12549, 0.129285, 0.047293, 0.290788},  {0.156863, 0.183429, 0.040329, 0.354971},
        {0.188235, 0.238273, 0.036621, 0.396353}, {0.219608, 0.290763, 0.045644, 0.418637},
        {0.25098, 0.3415, 0.062325, 0.429425},    {0.282353, 0.391453, 0.080927, 0.433109},
        {0.313725, 0.441207, 0.099338, 0.431594}, {0.345098, 0.491022, 0.117179, 0.425552},
        {0.376471, 0.54092, 0.134729, 0.415123},  {0.407843, 0.590734, 0.152563, 0.40029},
        {0.439216, 0.640135, 0.171438, 0.381065}, {0.470588, 0.688653, 0.192239, 0.357603},
        {0.501961, 0.735683, 0.215906, 0.330245}, {0.533333, 0.780517, 0.243327, 0.299523},
        {0.564706, 0.822386, 0.275197, 0.266085}, {0.596078, 0.860533, 0.311892, 0.230606},
        {0.627451, 0.894305, 0.353399, 0.193584}, {0.658824, 0.923215, 0.399359, 0.155193},
        {0.690196, 0.946965, 0.449191, 0.115272}, {0.721569, 0.965397, 0.502249, 0.073859},
        {0.752941, 0.978422, 0.557937, 0.034931}, {0.784314, 0.985952, 0.61575, 0.025592},
        {0.815686, 0.987874, 0.675267, 0.065257}, {0.847059, 0.984075, 0.736087, 0.129527},
        {0.878431, 0.974638, 0.797692, 0.206332}, {0.909804, 0.960626, 0.859069, 0.29801},
        {0.941176, 0.947594, 0.917399, 0.410665}, {0.972549, 0.954529, 0.965896, 0.540361},
        {1, 0.988362, 0.998364, 0.644924}}},
      {"Rainbow Uniform", "rainbow", ColorSpace::rgb,
       {{0, 0.02, 0.3813, 0.9981},                 {0.0238095, 0.0200001, 0.424268, 0.96907},
        {0.047619, 0.02, 0.467234, 0.940033},      {0.0714286, 0.02, 0.5102, 0.911},
        {0.0952381, 0.0200001, 0.546401, 0.872669}, {0.119048, 0.02, 0.5826, 0.834333},
        {0.142857, 0.02, 0.6188, 0.796},           {0.166667, 0.0200001, 0.652535, 0.749802},
        {0.190476, 0.02, 0.686267, 0.7036},        {0.214286, 0.02, 0.72, 0.6574},
        {0.238095, 0.0200001, 0.757035, 0.603735}, {0.261905, 0.02, 0.794067, 0.550066},
        {0.285714, 0.02, 0.8311, 0.4964},          {0.309524, 0.0213543, 0.864537, 0.428558},
        {0.333333, 0.0233129, 0.897999, 0.360739}, {0.357143, 0.0159761, 0.931048, 0.292563},
        {0.380952, 0.274211, 0.952563, 0.153568},  {0.404762, 0.493355, 0.961904, 0.111195},
        {0.428571, 0.6439, 0.9773, 0.0469},       {0.452381, 0.762402, 0.98467, 0.0346002},
        {0.47619, 0.880901, 0.992033, 0.0222999},  {0.5, 0.999529, 0.999519, 0.0134885},
        {0.52381, 0.999403, 0.955036, 0.0790666},  {0.547619, 0.9994, 0.910666, 0.148134},
        {0.571429, 0.9994, 0.8663, 0.2172},        {0.595238, 0.99927, 0.818036, 0.217201},
        {0.619048, 0.999133, 0.769766, 0.2172},    {0.642857, 0.999, 0.7215, 0.2172},
        {0.666667, 0.999136, 0.673436, 0.217201},  {0.690476, 0.999267, 0.625366, 0.2172},
        {0.714286, 0.9994, 0.5773, 0.2172},        {0.738095, 0.999403, 0.521068, 0.217201},
        {0.761905, 0.9994, 0.464833, 0.2172},      {0.785714, 0.9994, 0.4086, 0.2172},
        {0.809524, 0.99476, 0.331773, 0.211231},   {0.833333, 0.986713, 0.259518, 0.190122},
        {0.857143, 0.991246, 0.147994, 0.210789},  {0.880952, 0.949903, 0.116867, 0.252901},
        {0.904762, 0.9032, 0.0784329, 0.2918},     {0.928571, 0.8565, 0.04, 0.3307},
        {0.952381, 0.798903, 0.0433335, 0.358434}, {0.97619, 0.741299, 0.0466667, 0.386167},
        {1, 0.6837, 0.05, 0.4139}}},
      {"Black-Body Radiation", "blackbody", ColorSpace::rgb,
       {{0, 0, 0, 0}, {0.4, 0.901960784314, 0, 0}, {0.8, 0.901960784314, 0.901960784314, 0}, {1, 1, 1, 1}}},
      {"Jet", "jet", ColorSpace::rgb,
       {{-1, 0, 0, 0.5625},
        {-0.777778, 0, 0, 1},
        {-0.269841, 0, 1, 1},
        {-0.015873, 0.5, 1, 0.5},
        {0.238095, 1, 1, 0},
        {0.746032, 1, 0, 0},
        {1, 0.5, 0, 0}}},
      {"Grayscale", "gray", ColorSpace::rgb, {{0, 0, 0, 0}, {1, 1, 1, 1}}},
  };
  return all;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// ------------------------------------------------------ colour spaces
// sRGB <-> CIE XYZ (D65) <-> CIELAB, with the constants VTK uses, so the
// Diverging and Lab maps look as they do in ParaView.
double to_linear(double c) { return c > 0.04045 ? std::pow((c + 0.055) / 1.055, 2.4) : c / 12.92; }
double to_srgb(double c) { return c > 0.0031308 ? 1.055 * std::pow(c, 1 / 2.4) - 0.055 : 12.92 * c; }

constexpr double kWhite[3] = {0.9505, 1.0, 1.089};

double lab_f(double t) { return t > 0.008856 ? std::cbrt(t) : 7.787 * t + 16.0 / 116; }
double lab_f_inverse(double f) {
  const double cube = f * f * f;
  return cube > 0.008856 ? cube : (f - 16.0 / 116) / 7.787;
}

Rgb rgb_to_lab(const Rgb& c) {
  const double r = to_linear(c[0]), g = to_linear(c[1]), b = to_linear(c[2]);
  const double xyz[3] = {r * 0.4124 + g * 0.3576 + b * 0.1805, r * 0.2126 + g * 0.7152 + b * 0.0722,
                         r * 0.0193 + g * 0.1192 + b * 0.9505};
  const double fx = lab_f(xyz[0] / kWhite[0]), fy = lab_f(xyz[1] / kWhite[1]),
               fz = lab_f(xyz[2] / kWhite[2]);
  return {116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)};
}

Rgb lab_to_rgb(const Rgb& lab) {
  const double fy = (lab[0] + 16) / 116, fx = lab[1] / 500 + fy, fz = fy - lab[2] / 200;
  const double x = kWhite[0] * lab_f_inverse(fx), y = kWhite[1] * lab_f_inverse(fy),
               z = kWhite[2] * lab_f_inverse(fz);
  const double lin[3] = {x * 3.2406 + y * -1.5372 + z * -0.4986, x * -0.9689 + y * 1.8758 + z * 0.0415,
                         x * 0.0557 + y * -0.2040 + z * 1.0570};
  Rgb out;
  for (int c = 0; c < 3; ++c) out[c] = std::clamp(to_srgb(lin[c]), 0.0, 1.0);
  return out;
}

// Moreland's Msh: magnitude, saturation (angle from the L axis), hue.
Rgb lab_to_msh(const Rgb& lab) {
  const double m = std::sqrt(lab[0] * lab[0] + lab[1] * lab[1] + lab[2] * lab[2]);
  const double s = m > 0.001 ? std::acos(std::clamp(lab[0] / m, -1.0, 1.0)) : 0;
  const double h = s > 0.001 ? std::atan2(lab[2], lab[1]) : 0;
  return {m, s, h};
}

Rgb msh_to_lab(const Rgb& msh) {
  return {msh[0] * std::cos(msh[1]), msh[0] * std::sin(msh[1]) * std::cos(msh[2]),
          msh[0] * std::sin(msh[1]) * std::sin(msh[2])};
}

double angle_between(double a, double b) {
  double d = std::fmod(std::abs(a - b), 2 * kPi);
  return d > kPi ? 2 * kPi - d : d;
}

// The hue an unsaturated end takes so the map does not swing through
// other hues on its way to grey.
double adjusted_hue(const Rgb& saturated, double unsaturated_m) {
  if (saturated[0] >= unsaturated_m - 0.1) return saturated[2];
  const double spin = saturated[1] * std::sqrt(unsaturated_m * unsaturated_m - saturated[0] * saturated[0]) /
                      (saturated[0] * std::sin(saturated[1]));
  return saturated[2] > -0.3 * kPi ? saturated[2] + spin : saturated[2] - spin;
}

Rgb diverging(const Rgb& c1, const Rgb& c2, double t) {
  Rgb a = lab_to_msh(rgb_to_lab(c1)), b = lab_to_msh(rgb_to_lab(c2));
  // Two saturated, distinct hues: pass through white in the middle.
  if (a[1] > 0.05 && b[1] > 0.05 && angle_between(a[2], b[2]) > kPi / 3) {
    const double mid = std::max({a[0], b[0], 88.0});
    if (t < 0.5) {
      b = {mid, 0, 0};
      t *= 2;
    } else {
      a = {mid, 0, 0};
      t = 2 * t - 1;
    }
  }
  if (a[1] < 0.05 && b[1] > 0.05) a[2] = adjusted_hue(b, a[0]);
  else if (b[1] < 0.05 && a[1] > 0.05) b[2] = adjusted_hue(a, b[0]);
  Rgb msh;
  for (int c = 0; c < 3; ++c) msh[c] = (1 - t) * a[c] + t * b[c];
  return lab_to_rgb(msh_to_lab(msh));
}

Rgb rgb_to_hsv(const Rgb& c) {
  const double mx = std::max({c[0], c[1], c[2]}), mn = std::min({c[0], c[1], c[2]}), d = mx - mn;
  double h = 0;
  if (d > 0) {
    if (mx == c[0]) h = (c[1] - c[2]) / d;
    else if (mx == c[1]) h = 2 + (c[2] - c[0]) / d;
    else h = 4 + (c[0] - c[1]) / d;
    h /= 6;
    if (h < 0) h += 1;
  }
  return {h, mx > 0 ? d / mx : 0, mx};
}

Rgb hsv_to_rgb(const Rgb& hsv) {
  const double h = 6 * (hsv[0] - std::floor(hsv[0])), s = hsv[1], v = hsv[2];
  const int sector = std::min(int(h), 5);
  const double f = h - sector, p = v * (1 - s), q = v * (1 - s * f), u = v * (1 - s * (1 - f));
  switch (sector) {
    case 0: return {v, u, p};
    case 1: return {q, v, p};
    case 2: return {p, v, u};
    case 3: return {p, q, v};
    case 4: return {u, p, v};
    default: return {v, p, q};
  }
}

Rgb interpolate(ColorSpace space, const Rgb& a, const Rgb& b, double t) {
  Rgb out;
  switch (space) {
    case ColorSpace::rgb:
      for (int c = 0; c < 3; ++c) out[c] = (1 - t) * a[c] + t * b[c];
      return out;
    case ColorSpace::diverging:
      return diverging(a, b, t);
    case ColorSpace::lab: {
      const Rgb la = rgb_to_lab(a), lb = rgb_to_lab(b);
      for (int c = 0; c < 3; ++c) out[c] = (1 - t) * la[c] + t * lb[c];
      return lab_to_rgb(out);
    }
    case ColorSpace::hsv: {
      Rgb ha = rgb_to_hsv(a), hb = rgb_to_hsv(b);
      if (std::abs(ha[0] - hb[0]) > 0.5) (ha[0] < hb[0] ? ha[0] : hb[0]) += 1;  // the short way
      for (int c = 0; c < 3; ++c) out[c] = (1 - t) * ha[c] + t * hb[c];
      return hsv_to_rgb(out);
    }
  }
  return a;
}

// The piece [k, k+1] of points with ascending x that holds `x`; `upper`
// picks the piece above a repeated x (a step).
template <class P>
size_t piece_of(const std::vector<P>& points, double x) {
  auto it = std::upper_bound(points.begin(), points.end(), x, [](double v, const P& p) { return v < p.x; });
  size_t k = size_t(it - points.begin());
  return std::clamp<size_t>(k, 1, points.size() - 1) - 1;
}

Rgb color_in_piece(const ColorMap& m, size_t k, double x) {
  const ColorPoint& a = m.colors[k];
  const ColorPoint& b = m.colors[k + 1];
  const double t = b.x > a.x ? std::clamp((x - a.x) / (b.x - a.x), 0.0, 1.0) : 1.0;
  // The control points themselves exactly (the trip through Lab is not).
  if (t == 0) return {a.r, a.g, a.b};
  if (t == 1) return {b.r, b.g, b.b};
  return interpolate(m.space, {a.r, a.g, a.b}, {b.r, b.g, b.b}, t);
}

// ParaView's (vtkPiecewiseFunction's) curve between two opacity points:
// the midpoint moves where half the change is reached; sharpness goes from
// linear (0) through ever steeper S-curves to a step (1).
double opacity_in_piece(const ColorMap& m, size_t k, double x) {
  const OpacityPoint& a = m.opacity[k];
  const OpacityPoint& b = m.opacity[k + 1];
  double t = b.x > a.x ? std::clamp((x - a.x) / (b.x - a.x), 0.0, 1.0) : 1.0;
  const double mid = std::clamp(a.midpoint, 1e-5, 1 - 1e-5), sharp = a.sharpness;
  t = t < mid ? 0.5 * t / mid : 0.5 + 0.5 * (t - mid) / (1 - mid);
  if (sharp > 0.99) return t < 0.5 ? a.opacity : b.opacity;
  if (sharp < 0.01) return (1 - t) * a.opacity + t * b.opacity;
  if (t < 0.5) t = 0.5 * std::pow(2 * t, 1 + 10 * sharp);
  else if (t > 0.5) t = 1 - 0.5 * std::pow(2 * (1 - t), 1 + 10 * sharp);
  const double t2 = t * t, t3 = t2 * t;
  const double h1 = 2 * t3 - 3 * t2 + 1, h2 = -2 * t3 + 3 * t2, h3 = t3 - 2 * t2 + t, h4 = t3 - t2;
  const double slope = (1 - sharp) * (b.opacity - a.opacity);
  const double v = h1 * a.opacity + h2 * b.opacity + (h3 + h4) * slope;
  return std::clamp(v, std::min(a.opacity, b.opacity), std::max(a.opacity, b.opacity));
}

// ---------------------------------------------------------------- JSON
using nlohmann::json;

std::vector<double> numbers(const json& preset, const char* key, size_t group, const std::string& where) {
  const json& v = preset.at(key);
  if (!v.is_array()) throw Error(where + ": \"" + key + "\" is not an array");
  std::vector<double> out;
  out.reserve(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number())
      throw Error(where + ": \"" + key + "\"[" + std::to_string(i) + "] is not a number");
    out.push_back(v[i].get<double>());
    if (!std::isfinite(out.back()))
      throw Error(where + ": \"" + key + "\"[" + std::to_string(i) + "] is not finite");
  }
  if (out.size() % group)
    throw Error(where + ": \"" + key + "\" has " + std::to_string(out.size()) + " numbers, not a multiple of " +
                std::to_string(group));
  return out;
}

ColorSpace parse_space(const json& preset, const std::string& where) {
  if (!preset.contains("ColorSpace")) return ColorSpace::rgb;
  const json& v = preset["ColorSpace"];
  const std::string s = v.is_string() ? lower(v.get<std::string>()) : "";
  if (s == "rgb") return ColorSpace::rgb;
  if (s == "diverging") return ColorSpace::diverging;
  if (s == "lab" || s == "cielab") return ColorSpace::lab;
  if (s == "hsv") return ColorSpace::hsv;
  throw Error(where + ": \"ColorSpace\" " + v.dump() + " is not one of RGB, Diverging, Lab, CIELAB, HSV");
}

template <class P>
void check_ascending(const std::vector<P>& points, const char* key, const std::string& where) {
  for (size_t i = 1; i < points.size(); ++i)
    if (points[i].x < points[i - 1].x)
      throw Error(where + ": \"" + key + "\" point " + std::to_string(i) + " has x below the previous one's");
}

void check_unit(double v, const char* what, const char* key, size_t point, const std::string& where) {
  if (!(v >= 0 && v <= 1))
    throw Error(where + ": \"" + key + "\" point " + std::to_string(point) + ": " + what + " " +
                std::to_string(v) + " is outside [0,1]");
}

ColorMap colormap_from_preset(const json& preset, const std::string& source) {
  if (!preset.is_object()) throw Error(source + ": a colour map must be a JSON object");
  ColorMap m;
  m.source = source;
  if (preset.contains("Name") && preset["Name"].is_string()) m.name = preset["Name"].get<std::string>();
  const std::string where = source + (m.name.empty() ? "" : ": \"" + m.name + "\"");
  if (!preset.contains("RGBPoints"))
    throw Error(where + ": no \"RGBPoints\" (a ParaView colour map has [x r g b ...])");
  m.space = parse_space(preset, where);
  const std::vector<double> rgb = numbers(preset, "RGBPoints", 4, where);
  for (size_t i = 0; i < rgb.size(); i += 4) {
    m.colors.push_back({rgb[i], rgb[i + 1], rgb[i + 2], rgb[i + 3]});
    for (int c = 1; c <= 3; ++c) check_unit(rgb[i + c], "colour", "RGBPoints", i / 4, where);
  }
  if (m.colors.size() == 1) m.colors.push_back(m.colors[0]);  // one colour everywhere
  if (m.colors.empty()) throw Error(where + ": \"RGBPoints\" is empty");
  check_ascending(m.colors, "RGBPoints", where);
  if (preset.contains("Points")) {
    const std::vector<double> o = numbers(preset, "Points", 4, where);
    for (size_t i = 0; i < o.size(); i += 4) {
      m.opacity.push_back({o[i], o[i + 1], o[i + 2], o[i + 3]});
      check_unit(o[i + 1], "opacity", "Points", i / 4, where);
      check_unit(o[i + 2], "midpoint", "Points", i / 4, where);
      check_unit(o[i + 3], "sharpness", "Points", i / 4, where);
    }
    if (m.opacity.size() == 1) m.opacity.push_back(m.opacity[0]);
    check_ascending(m.opacity, "Points", where);
  }
  return m;
}

// --------------------------------------------------------- sampling
// Stretches the colour points' x range onto [0,255].
struct Stretch {
  double x0, scale;
  double s(double x) const { return (x - x0) * scale; }
  double x(double s) const { return x0 + s / scale; }
};

Stretch stretch_of(const ColorMap& m) {
  const double x0 = m.colors.front().x, x1 = m.colors.back().x;
  return {x0, x1 > x0 ? 255 / (x1 - x0) : 0};
}

// ParaView's opacity (reached over one unit distance) as attenuation.
double attenuation_of(double opacity) { return -std::log1p(-std::min(opacity, 0.999)); }

}  // namespace

// ------------------------------------------------------------ ColorMap
std::array<double, 3> ColorMap::color_at(double x) const {
  if (colors.empty()) return {0, 0, 0};
  if (colors.size() == 1) return {colors[0].r, colors[0].g, colors[0].b};
  return color_in_piece(*this, piece_of(colors, x), x);
}

double ColorMap::opacity_at(double x) const {
  if (opacity.empty()) return 0;
  if (opacity.size() == 1) return opacity[0].opacity;
  return opacity_in_piece(*this, piece_of(opacity, x), x);
}

std::vector<std::string> builtin_colormap_names() {
  std::vector<std::string> out;
  for (const Preset& p : presets()) out.push_back(p.name);
  return out;
}

ColorMap builtin_colormap(std::string_view name) {
  const std::string want = lower(name);
  for (const Preset& p : presets())
    if (want == lower(p.name) || want == p.short_name) return {p.name, p.space, p.colors, {}, p.name};
  std::string list;
  for (const Preset& p : presets()) list += std::string(list.empty() ? "" : ", ") + p.short_name + " (" + p.name + ")";
  throw Error("unknown colour map \"" + std::string(name) + "\"; the built-in ones are " + list);
}

ColorMap parse_colormap_json(std::string_view text, const std::string& source) {
  json doc;
  try {
    doc = json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {  // syntax, and numbers beyond double's range
    throw Error(source + ": not valid JSON: " + e.what());
  }
  try {
    if (doc.is_array()) {
      if (doc.empty()) throw Error(source + ": the JSON array holds no colour map");
      return colormap_from_preset(doc[0], source);
    }
    return colormap_from_preset(doc, source);
  } catch (const json::exception& e) {
    throw Error(source + ": " + e.what());
  }
}

namespace {
std::string read_text(const std::string& path) {
  require_regular_file(path);  // (a FIFO would block, /dev/zero never end)
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open: " + std::strerror(errno));
  std::string text((std::istreambuf_iterator<char>(in)), {});
  if (in.bad()) throw Error(path + ": read error");
  return text;
}
}  // namespace

ColorMap load_colormap_json(const std::string& path) { return parse_colormap_json(read_text(path), path); }

bool is_json_file(const std::string& path) {
  require_regular_file(path);
  std::ifstream in(path, std::ios::binary);
  // A UTF-8 byte order mark (editors on Windows write one) is not content.
  char bom[3] = {};
  if (!in.read(bom, 3) || std::string_view(bom, 3) != "\xEF\xBB\xBF") {
    in.clear();
    in.seekg(0);
  }
  char c;
  while (in.get(c))
    if (!std::isspace(static_cast<unsigned char>(c))) return c == '[' || c == '{';
  return false;
}

TransferFunction TransferFunction::from_colormap(const ColorMap& map) {
  if (map.colors.size() < 2) throw Error(map.source + ": a colour map needs at least 2 colour points");
  if (map.opacity.empty()) throw Error(map.source + ": the colour map has no opacity points");
  const Stretch st = stretch_of(map);
  // Where something changes: every control point inside the colour range.
  std::vector<double> breaks{0, 255};
  for (const ColorPoint& p : map.colors) breaks.push_back(st.s(p.x));
  for (const OpacityPoint& p : map.opacity)
    if (st.s(p.x) > 0 && st.s(p.x) < 255) breaks.push_back(st.s(p.x));
  std::sort(breaks.begin(), breaks.end());

  // Values on the piece between two breaks (the piece decides at a step).
  auto value = [&](double s, double piece_s) {
    const double x = st.scale > 0 ? st.x(s) : map.colors.front().x;
    const double px = st.scale > 0 ? st.x(piece_s) : x;
    const Rgb c = color_in_piece(map, piece_of(map.colors, px), x);
    const double o = map.opacity.size() == 1 ? map.opacity[0].opacity
                                             : opacity_in_piece(map, piece_of(map.opacity, px), x);
    return TransferPoint{s, c[0], c[1], c[2], attenuation_of(o)};
  };
  // Halves a piece until straight lines follow the colours and the opacity
  // they make to within 1/256.
  std::vector<TransferPoint> out;
  std::function<void(const TransferPoint&, const TransferPoint&, double, int)> refine =
      [&](const TransferPoint& a, const TransferPoint& b, double piece_s, int depth) {
        const double sm = 0.5 * (a.s + b.s);
        const TransferPoint m = value(sm, piece_s);
        const double err = std::max({std::abs(m.r - 0.5 * (a.r + b.r)), std::abs(m.g - 0.5 * (a.g + b.g)),
                                     std::abs(m.b - 0.5 * (a.b + b.b)),
                                     std::abs(std::exp(-m.a) - std::exp(-0.5 * (a.a + b.a)))});
        if (depth < 6 && err > 1.0 / 256) {
          refine(a, m, piece_s, depth + 1);
          out.push_back(m);
          refine(m, b, piece_s, depth + 1);
        }
      };
  auto same = [](const TransferPoint& p, const TransferPoint& q) {
    return p.s == q.s && p.r == q.r && p.g == q.g && p.b == q.b && p.a == q.a;
  };
  for (size_t k = 0; k + 1 < breaks.size(); ++k) {
    if (!(breaks[k + 1] > breaks[k])) continue;
    const double mid = 0.5 * (breaks[k] + breaks[k + 1]);
    const TransferPoint a = value(breaks[k], mid), b = value(breaks[k + 1], mid);
    if (out.empty() || !same(out.back(), a)) out.push_back(a);
    refine(a, b, mid, 0);
    out.push_back(b);
  }
  if (out.size() < 2) {  // all colour points at one x: one value everywhere
    const TransferPoint v = value(0, 0);
    out = {v, v};
    out[1].s = 255;
  }
  return TransferFunction(std::move(out), map.source);
}

// ----------------------------------------------------- automatic ramp
namespace {

// How far a point lies from the straight line between two others, in
// colour (absolute) and in attenuation (as a fraction of `full_attenuation`).
double line_error(const TransferPoint& a, const TransferPoint& b, const TransferPoint& m, double full_attenuation) {
  const double t = (m.s - a.s) / (b.s - a.s);
  auto lerp = [t](double u, double v) { return u + t * (v - u); };
  return std::max({std::abs(m.r - lerp(a.r, b.r)), std::abs(m.g - lerp(a.g, b.g)), std::abs(m.b - lerp(a.b, b.b)),
                   std::abs(m.a - lerp(a.a, b.a)) / full_attenuation});
}

// The fewest of `points` (greedily, first and last kept) that follow all
// of them to within `tolerance`.
std::vector<TransferPoint> follow_within(const std::vector<TransferPoint>& points, double tolerance,
                                         double full_attenuation) {
  std::vector<TransferPoint> out{points.front()};
  for (size_t i = 0; i + 1 < points.size();) {
    size_t j = i + 1;
    auto fits = [&](size_t end) {
      for (size_t k = i + 1; k < end; ++k)
        if (line_error(points[i], points[end], points[k], full_attenuation) > tolerance) return false;
      return true;
    };
    while (j + 1 < points.size() && fits(j + 1)) ++j;
    out.push_back(points[j]);
    i = j;
  }
  return out;
}

// The exact integrator splits a segment at every control point it crosses,
// and the packet kernels keep tables of up to 32 points in registers, so
// the histogram's points are thinned to at most that many: the smallest
// tolerance (from 1/256) at which straight lines between fewer points
// still follow them all.
std::vector<TransferPoint> thin_to(std::vector<TransferPoint> points, size_t max_points) {
  double full_attenuation = 0;
  for (const TransferPoint& p : points) full_attenuation = std::max(full_attenuation, p.a);
  if (points.size() <= max_points || !(full_attenuation > 0)) return points;
  for (double tolerance = 1.0 / 256;; tolerance *= 1.25) {
    std::vector<TransferPoint> out = follow_within(points, tolerance, full_attenuation);
    if (out.size() <= max_points) return out;
  }
}

}  // namespace

TransferFunction auto_transfer_function(std::span<const double> scalars, double lo, double hi,
                                        const ColorMap& colors, double path_units) {
  constexpr int kBins = 128;
  constexpr double kFloor = 0.03;      // the bulk keeps a trace of opacity
  constexpr double kDepth = 1.5;       // optical depth of a typical ray
  constexpr double kMaxAttenuation = 4;
  constexpr size_t kMaxPoints = 32;
  std::array<double, kBins> count{};
  const double width = hi > lo ? (hi - lo) / kBins : 0;
  double total = 0;
  for (double v : scalars) {
    if (!std::isfinite(v)) continue;
    const int bin = width > 0 ? std::clamp(int((v - lo) / width), 0, kBins - 1) : 0;
    count[bin] += 1;
    total += 1;
  }
  // A light [1 2 1] smoothing, so one empty bin between full ones does not
  // become an opaque stripe.
  std::array<double, kBins> mass{};
  for (int i = 0; i < kBins; ++i)
    mass[i] = (2 * count[i] + count[std::max(i - 1, 0)] + count[std::min(i + 1, kBins - 1)]) / 4;
  const double peak = *std::max_element(mass.begin(), mass.end());
  std::array<double, kBins> weight{};
  double mean = 0;
  for (int i = 0; i < kBins; ++i) {
    weight[i] = peak > 0 ? std::max(kFloor, 1 - std::sqrt(mass[i] / peak)) : 1;
    mean += total > 0 ? weight[i] * count[i] / total : weight[i] / kBins;
  }
  const double scale = kDepth / (std::max(mean, kFloor) * std::max(path_units, 1.0));

  // The colours spread over the 2 % to 98 % quantiles, where the values are,
  // so a few extreme values do not leave the bulk all one colour.
  double q_lo = 0, q_hi = 255;
  if (width > 0) {
    std::vector<double> finite;
    finite.reserve(scalars.size());
    for (double v : scalars)
      if (std::isfinite(v)) finite.push_back(std::clamp(255 * (v - lo) / (hi - lo), 0.0, 255.0));
    if (!finite.empty()) {
      auto quantile = [&](double q) {
        auto at = finite.begin() + std::ptrdiff_t(q * double(finite.size() - 1));
        std::nth_element(finite.begin(), at, finite.end());
        return *at;
      };
      q_lo = quantile(0.02);
      q_hi = quantile(0.98);
    }
  }
  std::vector<TransferPoint> points;
  auto add = [&](double s, double w) {
    const double t = colors.colors.empty() || !(q_hi > q_lo) ? 0 : std::clamp((s - q_lo) / (q_hi - q_lo), 0.0, 1.0);
    const double x =
        colors.colors.empty() ? 0 : colors.colors.front().x + t * (colors.colors.back().x - colors.colors.front().x);
    const Rgb c = colors.color_at(x);
    points.push_back({s, c[0], c[1], c[2], std::min(kMaxAttenuation, w * scale)});
  };
  add(0, weight[0]);
  for (int i = 0; i < kBins; ++i) add(255.0 * (i + 0.5) / kBins, weight[i]);
  add(255, weight[kBins - 1]);
  return TransferFunction(thin_to(std::move(points), kMaxPoints), "<automatic transfer function (" + colors.name + ")>");
}

double default_unit_distance(const Bounds& b, uint64_t cells) {
  const double dx = b.hi[0] - b.lo[0], dy = b.hi[1] - b.lo[1], dz = b.hi[2] - b.lo[2];
  const double diagonal = std::sqrt(dx * dx + dy * dy + dz * dz);
  if (!(diagonal > 0) || !std::isfinite(diagonal)) return 1;
  return cells ? diagonal / std::cbrt(double(cells)) : diagonal;
}

}  // namespace tetcast
