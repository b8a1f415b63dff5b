#pragma once
// Images encoded in memory (image_output.cpp), for writers that stage
// several files before committing them and for callers that want bytes.
#include <string>

#include "tetcast/render.hpp"

namespace tetcast {

// The bytes of `image` as the file `path` would hold them: PNG (straight
// 8-bit RGBA) or EXR (premultiplied float RGBA), by the extension. Throws
// Error naming `path` for another extension or a bad image.
std::string encode_image(const Image& image, const std::string& path);

// Throws Error unless `path` ends in .png or .exr (any case).
void check_image_extension(const std::string& path);

}  // namespace tetcast
