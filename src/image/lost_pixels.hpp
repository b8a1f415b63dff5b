#pragma once
// Pixels whose rays were lost, filled from their neighbours (render() does
// it for the rays it could not follow).
#include <cstdint>
#include <vector>

#include "tetcast/render.hpp"

namespace tetcast {

// Replaces each pixel marked in `lost` (one byte per pixel) by the mean of
// its unmarked 8 neighbours.
void fill_lost_pixels(Image& image, const std::vector<uint8_t>& lost);

}  // namespace tetcast
