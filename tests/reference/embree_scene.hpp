#pragma once
// The tests' name for the Embree visibility reference, which ships in the
// product for `tetcast verify` (src/verify/embree_scene.hpp).
#include "verify/embree_scene.hpp"

namespace tetcast::test {
using verify::EmbreeHit;
using verify::EmbreeScene;
}  // namespace tetcast::test
