// Fuzz target: ParaView colour-map JSON (--tf FILE.json). A refusal is a
// tetcast::Error; whatever is accepted must make a valid transfer function.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "tetcast/error.hpp"
#include "tetcast/transfer_function.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace tetcast;
  ColorMap map;
  try {
    map = parse_colormap_json(std::string_view(reinterpret_cast<const char*>(data), size), "<fuzz>");
  } catch (const Error&) {
    return 0;
  }
  if (map.opacity.empty()) map.opacity = {{map.colors.front().x, 0}, {map.colors.back().x, 1}};
  try {
    const TransferFunction tf = TransferFunction::from_colormap(map);
    for (int k = 0; k <= 16; ++k) {
      const ColorAttenuation v = tf.at(255.0 * k / 16);
      if (!(v.r >= 0 && v.r <= 1 && v.g >= 0 && v.g <= 1 && v.b >= 0 && v.b <= 1 && v.a >= 0 &&
            std::isfinite(v.a)))
        std::abort();
    }
  } catch (const Error&) {
  }
  return 0;
}
