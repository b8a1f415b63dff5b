#pragma once
// The integration parameters of a frame, from its options: one place for
// the renderer's walks and for the tests and benchmarks that run them.
#include "integration/integrator.hpp"
#include "tetcast/render.hpp"

namespace tetcast {

// Points into options.transfer: the options must outlive the result.
RayParams ray_params(const RenderOptions& options);

}  // namespace tetcast
