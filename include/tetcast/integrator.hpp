#pragma once
// How a ray's segments become a pixel (docs/design.md, "Integration"): the
// blend mode, and for the composite blend the integrator of a segment;
// their names as the command line, the Python module and the VTK mapper
// take them.
#include <optional>
#include <span>
#include <string_view>

namespace tetcast {

// `paper`: the paper's formulas (colour and opacity linear in depth);
// `exact`: emission-absorption, exact for a scalar linear along the ray.
// Used by the composite blend only; the other blends are exact anyway.
enum class Integrator { paper, exact };

const char* integrator_name(Integrator integrator);  // "paper", "exact"
// The integrator of that name; none for an unknown name.
std::optional<Integrator> parse_integrator(std::string_view name);
// Every integrator's name, for help texts and checks.
std::span<const char* const> integrator_names();

// VTK's vtkVolumeMapper blend modes, each exact for a scalar linear in
// every tet:
//   composite: emission-absorption front to back (with the integrator);
//   maximum / minimum: the scalar's extreme along the ray, coloured by the
//     transfer function, its opacity the transfer function's opacity there
//     (1 - e^-attenuation: the opacity over one unit distance);
//   average: the same for the length-weighted mean of the scalar over the
//     ray's path inside the mesh;
//   additive: emission and optical depth summed without occlusion, the
//     colour and the opacity each clamped at 1;
//   isosurface: the isosurfaces (RenderOptions::iso_values) alone.
// (The same order as vtkVolumeMapper's COMPOSITE_BLEND .. ISOSURFACE_BLEND.)
enum class BlendMode { composite, maximum, minimum, average, additive, isosurface };

const char* blend_name(BlendMode mode);  // "composite", "maximum", ...
std::optional<BlendMode> parse_blend(std::string_view name);
std::span<const char* const> blend_names();

}  // namespace tetcast
