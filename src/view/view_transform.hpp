#pragma once
// Prep.II: the per-frame transform of every point to screen space.
//
// Screen space: X grows to the right and Y downwards, in pixels, with the
// centre of pixel (i, j) at (i + 1/2, j + 1/2); Z is the distance along the
// view direction (world units). Rays are the lines X, Y = const, travelling
// towards +Z. The map is a rotation, a scale and a reflection of Y, whose
// determinant is positive, so tets stay positively oriented.
#include <vector>

#include <glm/vec3.hpp>

#include "tetcast/mesh.hpp"
#include "tetcast/render.hpp"

namespace tetcast {

struct ViewFrame {
  glm::dvec3 centre, right, up, view;
  double pixel_size = 1;  // world units per pixel
  int width = 0, height = 0;
};

// The camera of the documentation (docs/formats.md). Throws Error for a
// zero view direction, an up vector parallel to it, or a bad size/zoom.
ViewFrame make_view_frame(const Camera& camera, const Bounds& bounds);

// Screen coordinates of every point and the scalar normalised to [0,255]:
// double for the scalar reference path, float for the packet kernels.
template <class T>
struct ScreenArrays {
  std::vector<T> x, y, z, s;
  // Cell data rendered exactly: the normalised scalar of every tet (the
  // walk then uses it in place of s); empty for point data.
  std::vector<T> cell_s;
};
using ScreenPoints = ScreenArrays<double>;
using ScreenPointsF = ScreenArrays<float>;

// Normalises s to [0,255] over [lo, hi] (a constant field maps to 0). The
// float version rounds the double result, in parallel like the other.
void transform_points(const TetMesh& mesh, const ViewFrame& frame, double lo, double hi,
                      ScreenPoints& out);
void transform_points(const TetMesh& mesh, const ViewFrame& frame, double lo, double hi,
                      ScreenPointsF& out);

}  // namespace tetcast
