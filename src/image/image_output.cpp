// Image output through OpenImageIO: PNG as straight (unassociated) 8-bit
// RGBA, EXR as premultiplied float RGBA. Written under a temporary name in
// the same folder and renamed, so a reader never sees half an image.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <system_error>

#include <unistd.h>

#if TETCAST_HAVE_OPENIMAGEIO
#include <OpenImageIO/imageio.h>
#endif

#include "tetcast/error.hpp"
#include "tetcast/render.hpp"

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

#if TETCAST_HAVE_OPENIMAGEIO
void write_with_oiio(const Image& image, const std::string& format_path,
                     const std::string& temp_path, bool eight_bit) {
  auto out = OIIO::ImageOutput::create(format_path);
  if (!out) throw Error(format_path + ": cannot write images of this type: " + OIIO::geterror());
  OIIO::ImageSpec spec(image.width, image.height, 4,
                       eight_bit ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT);
  if (eight_bit) spec.attribute("oiio:UnassociatedAlpha", 1);
  if (!out->open(temp_path, spec)) throw Error(format_path + ": " + out->geterror());
  bool ok = eight_bit ? out->write_image(OIIO::TypeDesc::UINT8, to_straight_8bit(image).data())
                      : out->write_image(OIIO::TypeDesc::FLOAT, image.rgba.data());
  ok = out->close() && ok;
  if (!ok) throw Error(format_path + ": " + out->geterror());
}

#else  // built without OpenImageIO (CMakeLists.txt: TETCAST_WITH_OPENIMAGEIO)
void write_with_oiio(const Image&, const std::string& format_path, const std::string&, bool) {
  throw Error(format_path + ": this build of tetcast has no image output (built without OpenImageIO)");
}
#endif

}  // namespace

void write_image(const Image& image, const std::string& path) {
  namespace fs = std::filesystem;
  fs::path target(path);
  std::string ext = target.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext != ".png" && ext != ".exr")
    throw Error(path + ": unsupported image type '" + ext + "' (use .png or .exr)");
  if (image.width <= 0 || image.height <= 0 ||
      image.rgba.size() != size_t(image.width) * image.height * 4)
    throw Error(path + ": image buffer does not match its size");
  fs::path temp = target.parent_path() /
                  ("." + target.stem().string() + ".tmp-" + std::to_string(::getpid()) + ext);
  try {
    write_with_oiio(image, path, temp.string(), ext == ".png");
    std::error_code ec;
    fs::rename(temp, target, ec);
    if (ec) throw Error(path + ": cannot move the finished image into place: " + ec.message());
  } catch (...) {
    std::error_code ignore;
    fs::remove(temp, ignore);
    throw;
  }
}

}  // namespace tetcast
