// Renders a small made-up volume with the installed tetcast library: a cube
// of 3x3x3 points (8 hexes, 40 tets) with a scalar that grows from one
// corner to the opposite one. Writes example.png and prints the statistics.
#include <cstdio>
#include <utility>

#include <tetcast/tetcast.hpp>

int main() {
  constexpr int n = 3;  // points per side
  // A structured block of n^3 points (i fastest), whose cells are its
  // hexahedra: the split makes 5 tets of each, conforming across faces.
  tetcast::CellMesh cells;
  cells.structured_dims = {n, n, n};
  tetcast::DataArray scalar;
  scalar.name = "corner distance";
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        cells.add_point(i, j, k);
        scalar.values.push_back(i + j + k);
      }
  cells.point_data.push_back(std::move(scalar));
  cells.source = "example cube";

  try {
    tetcast::TetMesh mesh = tetcast::TetMesh::from_cells(std::move(cells));
    auto prepared = tetcast::prepare(std::move(mesh));

    tetcast::RenderOptions options;
    options.camera.view_dir = {-1, -0.7, -0.4};
    options.camera.width = options.camera.height = 64;
    options.unit_distance = 0.5;  // the cube is only 2 units wide: make it denser
    tetcast::RenderResult result = tetcast::render(*prepared, options);
    tetcast::write_image(result.image, "example.png");

    const tetcast::RenderStats& s = result.stats;
    std::printf("example.png: %dx%d, %llu active pixels, %llu samples, "
                "%llu degenerate, %llu fallback, %.6f s\n",
                s.width, s.height, (unsigned long long)s.active_pixels,
                (unsigned long long)s.samples, (unsigned long long)s.degenerate_pixels,
                (unsigned long long)s.fallback_pixels, s.total_s);
    if (s.active_pixels == 0) {
      std::fprintf(stderr, "example: no pixel sees the cube\n");
      return 1;
    }
  } catch (const tetcast::Error& e) {
    std::fprintf(stderr, "example: %s\n", e.what());
    return 1;
  }
  return 0;
}
