#include "image/lost_pixels.hpp"

namespace tetcast {

// The paper's last resort: a pixel whose ray could not be followed takes
// the mean of its 8 neighbours that could (premultiplied, so colour and
// opacity average consistently). Lost pixels are rare enough that this
// runs serially after the parallel loop.
void fill_lost_pixels(Image& image, const std::vector<uint8_t>& lost) {
  const int w = image.width, h = image.height;
  std::vector<float> filled = image.rgba;
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      if (!lost[size_t(j) * w + i]) continue;
      double sum[4] = {0, 0, 0, 0};
      int n = 0;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          int x = i + di, y = j + dj;
          if ((di == 0 && dj == 0) || x < 0 || y < 0 || x >= w || y >= h || lost[size_t(y) * w + x])
            continue;
          for (int k = 0; k < 4; ++k) sum[k] += image.pixel(x, y)[k];
          ++n;
        }
      if (n == 0) continue;
      for (int k = 0; k < 4; ++k) filled[4 * (size_t(j) * w + i) + k] = float(sum[k] / n);
    }
  image.rgba.swap(filled);
}

}  // namespace tetcast
