// The cold part of the binary decoder (see binary_decoder.hpp).
#include "io/binary_decoder.hpp"

#include "tetcast/error.hpp"

namespace tetcast::io {

void BinaryDecoder::fail_bounds(uint64_t offset, uint64_t count, uint64_t width) const {
  const std::string what = count == 1 ? "a " + std::to_string(width) + "-byte value"
                                      : std::to_string(count) + " values of " + std::to_string(width) + " bytes";
  throw Error((name_.empty() ? std::string() : std::string(name_) + ": ") + "byte " + std::to_string(offset) + ": " +
              what + " would run past the end of the " + std::to_string(bytes_.size()) + " bytes there are (truncated)");
}

}  // namespace tetcast::io
