#pragma once
// tetcast: ray casting of scalar fields on tetrahedral meshes.
#include "tetcast/camera.hpp"
#include "tetcast/error.hpp"
#include "tetcast/integrator.hpp"
#include "tetcast/io.hpp"
#include "tetcast/mesh.hpp"
#include "tetcast/progress.hpp"
#include "tetcast/render.hpp"
#include "tetcast/transfer_function.hpp"
