// Image output through OpenImageIO: PNG as straight (unassociated) 8-bit
// RGBA, EXR as premultiplied float RGBA. The image is encoded in memory
// (OIIO's writers do not report every failed write: a PNG on a full disk
// came out empty and "written") and the file written by OutputFile, whole
// or not at all.

#include <algorithm>
#include <cmath>
#include <vector>

#if TETCAST_HAVE_OPENIMAGEIO
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#endif

#include "io/output_file.hpp"
#include "tetcast/render.hpp"
#include "tetcast/error.hpp"

namespace tetcast {
namespace {

[[maybe_unused]] std::vector<uint8_t> to_straight_8bit(const Image& image) {
  std::vector<uint8_t> out(image.rgba.size());
  for (size_t p = 0; p < image.rgba.size(); p += 4) {
    float a = std::clamp(image.rgba[p + 3], 0.0f, 1.0f);
    for (int k = 0; k < 3; ++k) {
      float c = a > 0 ? std::clamp(image.rgba[p + k] / a, 0.0f, 1.0f) : 0.0f;
      out[p + k] = uint8_t(std::lround(c * 255));
    }
    out[p + 3] = uint8_t(std::lround(a * 255));
  }
  return out;
}

std::string lower_extension(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

}  // namespace

void check_image_extension(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext != ".png" && ext != ".exr")
    throw Error(path + ": unsupported image type '" + ext + "' (use .png or .exr)");
}

std::string encode_image(const Image& image, const std::string& path) {
  check_image_extension(path);
  if (image.width <= 0 || image.height <= 0 ||
      image.rgba.size() != size_t(image.width) * image.height * 4)
    throw Error(path + ": image buffer does not match its size");
#if TETCAST_HAVE_OPENIMAGEIO
  const bool eight_bit = lower_extension(path) == ".png";
  auto out = OIIO::ImageOutput::create(eight_bit ? "png" : "openexr");
  if (!out || !out->supports("ioproxy"))
    throw Error(path + ": cannot write images of this type: " + OIIO::geterror());
  OIIO::ImageSpec spec(image.width, image.height, 4, eight_bit ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT);
  if (eight_bit) spec.attribute("oiio:UnassociatedAlpha", 1);
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput memory(bytes);
  if (!out->set_ioproxy(&memory) || !out->open(path, spec)) throw Error(path + ": " + out->geterror());
  bool ok = eight_bit ? out->write_image(OIIO::TypeDesc::UINT8, to_straight_8bit(image).data())
                      : out->write_image(OIIO::TypeDesc::FLOAT, image.rgba.data());
  ok = out->close() && ok;
  if (!ok || bytes.empty()) throw Error(path + ": cannot encode the image: " + out->geterror());
  return std::string(bytes.begin(), bytes.end());
#else  // built without OpenImageIO (CMakeLists.txt: TETCAST_WITH_OPENIMAGEIO)
  throw Error(path + ": this build of tetcast has no image output (built without OpenImageIO)");
#endif
}

void write_image(const Image& image, const std::string& path) {
  check_output_path(path);  // a bad path fails before the encoding
  write_file(path, encode_image(image, path));
}

}  // namespace tetcast
