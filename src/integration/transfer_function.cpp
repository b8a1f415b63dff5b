#include "tetcast/transfer_function.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string_view>

#include "tetcast/error.hpp"
#include "tetcast/io.hpp"

namespace tetcast {
namespace {

// Shortest text that reads back as the same double.
std::string num(double v) {
  char buf[32];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

bool in_range(double v, double lo, double hi) { return v >= lo && v <= hi; }  // false for NaN

// What is wrong with control point p following prev (nullptr for the first),
// or an empty string when it is fine.
std::string point_problem(const TransferPoint& p, const TransferPoint* prev) {
  if (!in_range(p.s, 0, 255)) return "s = " + num(p.s) + " is outside [0,255]";
  if (!in_range(p.r, 0, 1) || !in_range(p.g, 0, 1) || !in_range(p.b, 0, 1))
    return "colour (" + num(p.r) + ", " + num(p.g) + ", " + num(p.b) + ") is outside [0,1]";
  if (!(p.a >= 0) || !std::isfinite(p.a))
    return "attenuation " + num(p.a) + " must be finite and >= 0";
  // Equal s is allowed: two points at one s make a step.
  if (prev && p.s < prev->s)
    return "s = " + num(p.s) + " is below the previous point's s = " + num(prev->s) +
           " (points must be in ascending s)";
  return {};
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// Splits text at whitespace.
std::vector<std::string_view> tokens(std::string_view text) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && is_space(text[i])) ++i;
    size_t start = i;
    while (i < text.size() && !is_space(text[i])) ++i;
    if (i > start) out.push_back(text.substr(start, i - start));
  }
  return out;
}

// A whole token as a double (locale independent); false if it is not one.
bool parse_double(std::string_view token, double& value) {
  if (token.size() > 1 && token[0] == '+') token.remove_prefix(1);
  auto res = std::from_chars(token.data(), token.data() + token.size(), value);
  return res.ec == std::errc() && res.ptr == token.data() + token.size();
}

// Parses `s r g b a`; false when the fields are not exactly five numbers.
bool parse_point(const std::vector<std::string_view>& fields, TransferPoint& p) {
  if (fields.size() != 5) return false;
  double v[5];
  for (int i = 0; i < 5; ++i)
    if (!parse_double(fields[i], v[i])) return false;
  p = {v[0], v[1], v[2], v[3], v[4]};
  return true;
}

std::string excerpt(std::string_view text) {
  constexpr size_t kMax = 60;
  std::string s(text.substr(0, kMax));
  if (text.size() > kMax) s += "...";
  return "'" + s + "'";
}

ColorAttenuation value_of(const TransferPoint& p) { return {p.r, p.g, p.b, p.a}; }

}  // namespace

TransferFunction::TransferFunction(std::vector<TransferPoint> points, std::string source)
    : points_(std::move(points)) {
  for (size_t i = 0; i < points_.size(); ++i) {
    std::string why = point_problem(points_[i], i ? &points_[i - 1] : nullptr);
    if (!why.empty()) throw Error(source + ": point " + std::to_string(i + 1) + ": " + why);
  }
  if (points_.size() < 2)
    throw Error(source + ": needs at least 2 control points, got " +
                std::to_string(points_.size()));
}

TransferFunction TransferFunction::load(const std::string& path) {
  // Before an ifstream opens it: a directory "opens" and reads nothing, a
  // FIFO blocks, a device never ends.
  require_regular_file(path);
  if (is_json_file(path)) {
    ColorMap map = load_colormap_json(path);
    // Without "Points", ParaView's default opacity: 0 to 1 over the range.
    if (map.opacity.empty())
      map.opacity = {{map.colors.front().x, 0}, {map.colors.back().x, 1}};
    return from_colormap(map);
  }
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open: " + std::strerror(errno));

  std::vector<TransferPoint> points;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    std::string_view text(line);
    text = text.substr(0, text.find('#'));
    auto fields = tokens(text);
    if (fields.empty()) continue;
    auto where = path + ": line " + std::to_string(line_no) + ": ";
    TransferPoint p;
    if (!parse_point(fields, p))
      throw Error(where + "expected 5 numbers 's r g b a', got " + excerpt(line));
    std::string why = point_problem(p, points.empty() ? nullptr : &points.back());
    if (!why.empty()) throw Error(where + why);
    points.push_back(p);
  }
  if (in.bad()) throw Error(path + ": line " + std::to_string(line_no + 1) + ": read error");
  if (points.size() < 2)
    throw Error(path + ": line " + std::to_string(std::max(line_no, 1)) + ": file ends after " +
                std::to_string(points.size()) + " control point(s); at least 2 are needed");
  return TransferFunction(std::move(points), path);
}

TransferFunction TransferFunction::default_function() {
  // Blue -> cyan -> green -> yellow -> red; attenuation rises from nothing
  // (low scalars transparent) to 1 per unit distance, so the interior of a
  // volume stays visible behind the dense high values.
  return TransferFunction({{0.0, 0, 0, 1, 0.0},
                           {63.75, 0, 1, 1, 0.1},
                           {127.5, 0, 1, 0, 0.3},
                           {191.25, 1, 1, 0, 0.6},
                           {255.0, 1, 0, 0, 1.0}},
                          "<default transfer function>");
}

ColorAttenuation TransferFunction::at(double s) const {
  // First point above s: at a step (equal s) this picks the upper piece.
  auto hi = std::upper_bound(points_.begin(), points_.end(), s,
                             [](double v, const TransferPoint& p) { return v < p.s; });
  if (hi == points_.begin()) return value_of(points_.front());
  if (hi == points_.end()) return value_of(points_.back());
  const TransferPoint& lo = *(hi - 1);
  double t = (s - lo.s) / (hi->s - lo.s);  // hi->s > lo.s by the choice of hi
  double u = 1 - t;
  return {u * lo.r + t * hi->r, u * lo.g + t * hi->g, u * lo.b + t * hi->b, u * lo.a + t * hi->a};
}

}  // namespace tetcast
