#pragma once
// Piecewise-linear transfer function on the normalised scalar range [0,255].
#include <string>
#include <vector>

namespace tetcast {

struct TransferPoint {
  double s;           // normalised scalar in [0,255], ascending
  double r, g, b;     // colour in [0,1]
  double a;           // attenuation (opacity per unit distance), >= 0
};

struct ColorAttenuation {
  double r, g, b, a;
};

class TransferFunction {
 public:
  // At least two points, s ascending within [0,255]; throws Error otherwise.
  explicit TransferFunction(std::vector<TransferPoint> points,
                            std::string source = "<memory>");

  // Text file: one `s r g b a` per line, `#` starts a comment.
  static TransferFunction load(const std::string& path);
  // A colour ramp (blue, cyan, green, yellow, red) with rising attenuation.
  static TransferFunction default_function();

  // Values beyond the ends clamp to the end points.
  ColorAttenuation at(double s) const;
  const std::vector<TransferPoint>& points() const { return points_; }

 private:
  std::vector<TransferPoint> points_;
};

}  // namespace tetcast
