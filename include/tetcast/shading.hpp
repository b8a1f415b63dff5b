#pragma once
// Shading of the volume and of the isosurfaces (docs/design.md,
// "Shading"): Blinn-Phong with white light, normals from the gradient of
// the scalar, and vtkVolumeProperty's gradient opacity.
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

namespace tetcast {

// Where a normal comes from: `flat`, the tet's own gradient (constant in
// it: the scalar is linear there); `smooth`, the gradients at the tet's
// points (each the volume-weighted mean of the gradients of the tets
// around the point), interpolated linearly inside the tet.
enum class Normals { flat, smooth };

const char* normals_name(Normals normals);  // "flat", "smooth"
std::optional<Normals> parse_normals(std::string_view name);
std::span<const char* const> normals_names();

// One point of the gradient opacity function: at gradient magnitude
// `magnitude` (data units of the scalar per world unit of length), the
// volume's attenuation is multiplied by `opacity`. Linear in between,
// constant beyond the ends (vtkPiecewiseFunction's clamping).
struct GradientOpacityPoint {
  double magnitude = 0, opacity = 1;
};

struct Shading {
  // Lighting of the volume (composite blend) and of the isosurfaces.
  // The coefficients' defaults are vtkVolumeProperty's, so that the CLI,
  // Python and the VTK mapper give one image for one set of settings.
  bool shade = false;
  double ambient = 0, diffuse = 1, specular = 0, specular_power = 10;
  // The world direction towards the light; none: a headlight (the light
  // along the view direction, for perspective cameras along each ray).
  std::optional<glm::dvec3> light_dir;
  Normals normals = Normals::flat;
  // Multiplies the volume's attenuation by a function of the gradient's
  // magnitude; empty: off (with or without `shade`). Magnitudes ascending.
  std::vector<GradientOpacityPoint> gradient_opacity;

  // Whether a frame needs the gradients at all.
  bool active() const { return shade || !gradient_opacity.empty(); }
};

}  // namespace tetcast
