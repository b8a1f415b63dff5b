#pragma once
// The integration parameters of a frame, from its options: one place for
// the renderer's walks and for the tests and benchmarks that run them.
#include "integration/integrator.hpp"
#include "tetcast/render.hpp"

namespace tetcast {

// Points into options.transfer and `iso`: both must outlive the result.
RayParams ray_params(const RenderOptions& options, const IsoSurfaces* iso = nullptr);

// The options' isosurfaces for a frame whose scalars are normalised over
// [lo, hi]: values as normalised scalars, colours premultiplied by the
// opacity.
IsoSurfaces iso_surfaces(const RenderOptions& options, double lo, double hi);

}  // namespace tetcast
