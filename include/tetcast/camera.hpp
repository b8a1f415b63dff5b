#pragma once
// The camera of a frame: the fitted orthographic view of the paper, a
// camera placed in the scene (vtkCamera's parameters), or the explicit
// matrices a renderer sets. The view stage (src/view) turns it into the
// screen-space map of Prep.II.
#include <optional>
#include <utility>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

namespace tetcast {

// A camera placed in the scene, with the parameters of VTK's vtkCamera.
struct SceneCamera {
  glm::dvec3 position{0, 0, 1};
  glm::dvec3 focal_point{0, 0, 0};
  glm::dvec3 view_up{0, 1, 0};
  double view_angle = 30;      // full vertical angle, degrees (perspective)
  bool parallel = false;       // orthographic projection instead
  double parallel_scale = 1;   // orthographic: half the image height, world units
  // Near and far distances from the position along the view axis. Default:
  // fitted to the mesh bounds (VTK's ResetCameraClippingRange), the near
  // plane at least far / 1000 when the camera is inside the bounds.
  std::optional<std::pair<double, double>> clipping_range;
};

// Explicit matrices, as a renderer (VTK, IceT) sets them, OpenGL
// conventions: the eye looks down -z of eye space; clip-space depth
// spans [-1, 1] between the near and far planes; NDC x, y in [-1, 1]
// span the image (y up). The projection is perspective (last row
// 0 0 -1 0, up to scale) or orthographic (0 0 0 1).
struct CameraMatrices {
  glm::dmat4 view{1.0};        // world to eye
  glm::dmat4 projection{1.0};  // eye to clip
};

// The camera. By default an orthographic view fitted to the mesh: the view
// box is centred on the mesh bounding box; r is half its diagonal; the
// image height spans 2r/zoom; depth runs from -r to r about the centre.
// A scene camera or explicit matrices replace that fitted view (then
// view_dir, up and zoom are unused; `matrices` wins over `scene`).
// Rays start at the near plane: inside the mesh, in the tet that holds
// their start point.
struct Camera {
  glm::dvec3 view_dir{-1, -1, -1};  // direction the rays travel
  std::optional<glm::dvec3> up;   // default: +z or +y, least parallel
  double zoom = 1.0;
  int width = 512;
  int height = 512;
  std::optional<SceneCamera> scene;
  std::optional<CameraMatrices> matrices;
};

}  // namespace tetcast
