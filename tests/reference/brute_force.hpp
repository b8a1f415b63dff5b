#pragma once
// The tests' name for the brute-force reference, which ships in the
// product for `tetcast verify` (src/verify/brute_force.hpp).
#include "verify/brute_force.hpp"

namespace tetcast::test {
using verify::BruteForce;
using verify::RaySegment;
using verify::reference_render;
using verify::ReferenceImage;
}  // namespace tetcast::test
