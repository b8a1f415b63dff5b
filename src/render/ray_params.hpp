#pragma once
// The integration parameters of a frame, from its options: one place for
// the renderer's walks and for the tests and benchmarks that run them.
#include <memory>

#include "integration/integrator.hpp"
#include "integration/shading.hpp"
#include "scene/prepared_mesh.hpp"
#include "tetcast/render.hpp"

namespace tetcast {

// Points into options.transfer, `iso` and `shading`: they must outlive the
// result.
RayParams ray_params(const RenderOptions& options, const IsoSurfaces* iso = nullptr,
                     const ShadingFrame* shading = nullptr);

// The frame's gradients when options.shading is active, else null. Throws
// Error for cell data rendered exactly (no gradient) or bad settings.
// `packets`: the packet walk shades the frame (from per-tet light rows), so
// no table of the tets' gradients is kept.
std::unique_ptr<const ShadingFrame> shading_frame(const PreparedMesh& mesh, const RenderOptions& options,
                                                  bool packets = false);

// The options' isosurfaces for a frame whose scalars are normalised over
// [lo, hi]: values as normalised scalars, colours premultiplied by the
// opacity.
IsoSurfaces iso_surfaces(const RenderOptions& options, double lo, double hi);

}  // namespace tetcast
