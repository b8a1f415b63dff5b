// The render call as a user sees it: thread count and concurrency do not
// change the image, the camera follows its documented formula, images are
// written as documented (or not at all), and options behave.
#include <filesystem>
#include <fstream>
#include <thread>

#if TETCAST_HAVE_OPENIMAGEIO
#include <OpenImageIO/imageio.h>
#endif
#include <glm/geometric.hpp>

#include "image/lost_pixels.hpp"
#include "reference/meshes.hpp"
#include "test_util.hpp"
#include "tetcast/tetcast.hpp"

namespace tetcast {
namespace {

namespace fs = std::filesystem;

RenderOptions small_view(glm::dvec3 dir, int w, int h) {
  RenderOptions o;
  o.camera.view_dir = dir;
  o.camera.width = w;
  o.camera.height = h;
  return o;
}

TEST(Render, ThreadCountDoesNotChangeTheImage) {
  auto pm = prepare(make_demo_mesh());
  RenderOptions o = small_view({-1, -0.3, -0.6}, 160, 120);
  o.threads = 1;
  RenderResult one = render(*pm, o);
  for (int threads : {2, 7}) {
    o.threads = threads;
    RenderResult r = render(*pm, o);
    EXPECT_EQ(r.image.rgba, one.image.rgba) << threads << " threads";
    EXPECT_EQ(r.stats.samples, one.stats.samples);
    EXPECT_EQ(r.stats.active_pixels, one.stats.active_pixels);
    EXPECT_EQ(r.stats.degenerate_pixels, one.stats.degenerate_pixels);
  }
  EXPECT_GT(one.stats.active_pixels, 1000u);
}

TEST(Render, ConcurrentCallsOnOnePreparedMesh) {
  auto pm = prepare(test::cavity_grid());
  std::vector<RenderOptions> views;
  for (int k = 0; k < 4; ++k) views.push_back(small_view(test::random_direction(40 + k), 64, 48));
  std::vector<RenderResult> serial, parallel(views.size());
  for (const auto& v : views) serial.push_back(render(*pm, v));
  std::vector<std::thread> workers;
  for (size_t k = 0; k < views.size(); ++k)
    workers.emplace_back([&, k] { parallel[k] = render(*pm, views[k]); });
  for (auto& w : workers) w.join();
  for (size_t k = 0; k < views.size(); ++k) EXPECT_EQ(parallel[k].image.rgba, serial[k].image.rgba);
}

// Arrays kept from a frame of another size, view, mesh, camera or path
// must not show through: every frame rendered in one FrameBuffers is the
// frame rendered afresh, to the bit, and so is a frame whose buffers
// another render holds (it makes its own).
TEST(Render, ReusedFrameBuffersDoNotChangeTheImage) {
  auto demo = prepare(make_demo_mesh());
  auto cavity = prepare(test::cavity_grid());
  TetMesh per_cell = make_demo_mesh();
  per_cell.cell_scalar.resize(per_cell.tet_count());
  for (size_t t = 0; t < per_cell.cell_scalar.size(); ++t) per_cell.cell_scalar[t] = double(t % 7);
  auto cells = prepare(std::move(per_cell));
  struct Frame {
    const PreparedMesh* mesh;
    RenderOptions options;
  };
  std::vector<Frame> frames;
  for (int k = 0; k < 3; ++k) {
    const int w = k == 1 ? 200 : 96, h = k == 1 ? 150 : 64;
    frames.push_back({demo.get(), small_view(test::random_direction(70 + k), w, h)});
    frames.push_back({cavity.get(), small_view(test::random_direction(80 + k), h, w)});
  }
  frames[3].options.integrator = Integrator::paper;
  frames.push_back({cells.get(), small_view({-1, -0.4, -0.2}, 90, 70)});
  // A perspective camera outside, and one inside the mesh (the near zone).
  const Bounds b = mesh_info(*demo).bounds;
  const glm::dvec3 lo(b.lo[0], b.lo[1], b.lo[2]), hi(b.hi[0], b.hi[1], b.hi[2]);
  for (glm::dvec3 eye : {hi + 1.5 * (hi - lo), 0.5 * (lo + hi) + glm::dvec3(0.01, 0.02, 0.03)}) {
    RenderOptions o = small_view({0, 0, -1}, 80, 60);
    SceneCamera s;
    s.position = eye;
    s.focal_point = lo + 0.3 * (hi - lo);
    s.view_up = {0, 0, 1};
    o.camera.scene = s;
    frames.push_back({demo.get(), o});
  }
  const size_t inside = frames.size() - 1;
  std::vector<float> limit(96 * 64, 0.6f);
  frames.push_back({demo.get(), small_view(test::random_direction(75), 96, 64)});
  frames.back().options.depth_limit = limit;
  frames.back().options.depth_opacity = 0.5;
  // The scalar path twice running, at two sizes.
  for (int k = 0; k < 2; ++k) {
    frames.push_back({cavity.get(), small_view(test::random_direction(90 + k), 60 + 30 * k, 50)});
    frames.back().options.isa = Isa::scalar;
  }
  FrameBuffers buffers;
  for (size_t k = 0; k < frames.size(); ++k) {
    const RenderResult fresh = render(*frames[k].mesh, frames[k].options);
    const RenderResult reused = render(*frames[k].mesh, frames[k].options, buffers);
    EXPECT_EQ(reused.image.rgba, fresh.image.rgba) << "frame " << k;
    EXPECT_EQ(reused.depth, fresh.depth) << "frame " << k;
    EXPECT_EQ(reused.stats.samples, fresh.stats.samples) << "frame " << k;
    EXPECT_EQ(reused.stats.frame_bytes, fresh.stats.frame_bytes) << "frame " << k;
    EXPECT_GT(reused.stats.active_pixels, 0u) << "frame " << k;
    EXPECT_GT(buffers.bytes(), 0u);
  }
  EXPECT_GT(render(*demo, frames[inside].options).stats.near_zone_pixels, 0u);
  // Four threads on one FrameBuffers: all but one render in their own arrays.
  std::vector<RenderResult> results(4);
  std::vector<std::thread> workers;
  for (size_t k = 0; k < results.size(); ++k)
    workers.emplace_back([&, k] { results[k] = render(*frames[k].mesh, frames[k].options, buffers); });
  for (auto& w : workers) w.join();
  for (size_t k = 0; k < results.size(); ++k)
    EXPECT_EQ(results[k].image.rgba, render(*frames[k].mesh, frames[k].options).image.rgba) << "thread " << k;
  EXPECT_TRUE(buffers.release());
  EXPECT_EQ(buffers.bytes(), 0u);
  EXPECT_EQ(render(*demo, frames[0].options, buffers).image.rgba, render(*demo, frames[0].options).image.rgba);
}

// Three small tets: two mark the corners of the bounding box, the third
// sits at a known point. Its pixels must be centred where the camera
// formula of docs/formats.md puts that point.
TetMesh marker_mesh(glm::dvec3 marker) {
  std::vector<double> xyz;
  std::vector<uint32_t> tets;
  auto add_tet = [&](glm::dvec3 c, double size) {
    uint32_t base = uint32_t(xyz.size() / 3);
    const glm::dvec3 offs[4] = {{-1, -1, -1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
    for (auto o : offs) {
      glm::dvec3 p = c + size * o;
      xyz.insert(xyz.end(), {p.x, p.y, p.z});
    }
    tets.insert(tets.end(), {base, base + 1, base + 2, base + 3});
  };
  add_tet({0, 0, 0}, 0.01);
  add_tet({10, 4, 2}, 0.01);
  add_tet(marker, 0.3);
  std::vector<double> scalars(xyz.size() / 3, 1.0);
  return TetMesh::from_arrays(xyz, tets, scalars);
}

TEST(Render, CameraFollowsTheDocumentedFormula) {
  const glm::dvec3 marker(7, 1, 1.5);
  auto pm = prepare(marker_mesh(marker));
  for (glm::dvec3 dir : {glm::dvec3(0, 0, -1), glm::dvec3(1, 2, -0.5), glm::dvec3(-1, 0.2, 0.1)}) {
    RenderOptions o = small_view(dir, 200, 150);
    o.camera.zoom = 1.3;
    // Faint, so alpha is proportional to the thickness crossed and the
    // alpha-weighted centroid of the pixels is the projected centroid of the tet.
    o.transfer = TransferFunction({{0, 1, 1, 1, 0.01}, {255, 1, 1, 1, 0.01}});
    RenderResult r = render(*pm, o);
    // The formula, written out independently of the library.
    glm::dvec3 view = glm::normalize(dir);
    glm::dvec3 up = std::abs(view.z) <= std::abs(view.y) ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
    glm::dvec3 right = glm::normalize(glm::cross(view, up));
    glm::dvec3 up2 = glm::cross(right, view);
    // bbox: -0.01 .. 10.01, -0.01 .. 4.01, -0.01 .. 2.01
    glm::dvec3 centre(5, 2, 1);
    double r_half = 0.5 * glm::length(glm::dvec3(10.02, 4.02, 2.02));
    glm::dvec3 centroid = marker + 0.3 * glm::dvec3(-0.5, -0.5, -0.5);
    double s = 2 * r_half / (1.3 * 150);
    // Pixel (i, j) is centred at centre + right (i + 1/2 - W/2) s + up' (H/2 - j - 1/2) s.
    double expect_i = glm::dot(centroid - centre, right) / s + 100 - 0.5;
    double expect_j = 75 - glm::dot(centroid - centre, up2) / s - 0.5;
    // Centroid of the pixels that see the marker (the corner tets are tiny).
    double si = 0, sj = 0, n = 0;
    for (int j = 0; j < 150; ++j)
      for (int i = 0; i < 200; ++i)
        if (r.image.pixel(i, j)[3] > 0) {
          double w = r.image.pixel(i, j)[3];
          si += w * i, sj += w * j, n += w;
        }
    ASSERT_GT(n, 0);
    // Pixel sampling of a ~10-pixel footprint: a small fraction of a pixel.
    EXPECT_NEAR(si / n, expect_i, 0.15) << "view " << dir.x << "," << dir.y << "," << dir.z;
    EXPECT_NEAR(sj / n, expect_j, 0.15);
  }
}

TEST(Render, BackgroundIsCompositedBehind) {
  auto pm = prepare(test::unit_cube_grid(4));
  RenderOptions o = small_view({0, 0, -1}, 40, 40);
  o.camera.zoom = 1;  // the cube covers the middle
  o.background = {1, 0, 0, 1};
  RenderResult r = render(*pm, o);
  const float* corner = r.image.pixel(0, 0);
  EXPECT_FLOAT_EQ(corner[0], 1);
  EXPECT_FLOAT_EQ(corner[1], 0);
  EXPECT_FLOAT_EQ(corner[3], 1);
  const float* mid = r.image.pixel(20, 20);
  EXPECT_FLOAT_EQ(mid[3], 1);  // opaque background everywhere
  EXPECT_LT(mid[0], 1);        // the volume shows in front
}

TEST(Render, EarlyTerminationStopsAtMaxAlpha) {
  auto pm = prepare(test::unit_cube_grid(6));
  RenderOptions o = small_view({0.3, 0.2, -1}, 48, 48);
  o.transfer = TransferFunction({{0, 1, 0.5, 0.2, 8}, {255, 0.2, 0.5, 1, 8}});
  o.max_alpha = 1;
  RenderResult full = render(*pm, o);
  o.max_alpha = 0.5;
  RenderResult early = render(*pm, o);
  EXPECT_LT(early.stats.samples, full.stats.samples);
  for (size_t p = 3; p < early.image.rgba.size(); p += 4)
    if (full.image.rgba[p] >= 0.5f) EXPECT_GE(early.image.rgba[p], 0.5f);
}

TEST(Render, RejectsBadOptions) {
  auto pm = prepare(test::unit_cube_grid(3));
  RenderOptions o = small_view({0, 0, 0}, 8, 8);
  EXPECT_THROW(render(*pm, o), Error);
  o = small_view({0, 0, 1}, 0, 8);
  EXPECT_THROW(render(*pm, o), Error);
  o = small_view({0, 0, 1}, 8, 8);
  o.camera.up = glm::dvec3(0, 0, 2);
  EXPECT_THROW(render(*pm, o), Error);
  o = small_view({0, 0, 1}, 8, 8);
  o.unit_distance = 0;
  EXPECT_THROW(render(*pm, o), Error);
  o = small_view({0, 0, 1}, 8, 8);
  o.scalar_range = std::make_pair(2.0, 1.0);
  EXPECT_THROW(render(*pm, o), Error);
}

// Reads the pixels as stored (no premultiplication of straight alpha).
#if TETCAST_HAVE_OPENIMAGEIO  // (arm64 cross build: scripts/check.sh)
std::vector<float> read_image(const fs::path& path, int& w, int& h, int& channels) {
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path.string(), &config);
  EXPECT_TRUE(in) << OIIO::geterror();
  if (!in) return {};
  const OIIO::ImageSpec& spec = in->spec();
  w = spec.width, h = spec.height, channels = spec.nchannels;
  std::vector<float> pixels(size_t(w) * h * channels);
  in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, pixels.data());
  return pixels;
}

TEST(ImageOutput, PngIsStraightAndExrIsPremultiplied) {
  auto pm = prepare(make_demo_mesh());
  RenderResult r = render(*pm, small_view({-1, -1, -1}, 64, 48));
  fs::path dir = test::temp_dir("image_output");
  write_image(r.image, (dir / "a.png").string());
  write_image(r.image, (dir / "a.exr").string());
  int w, h, c;
  std::vector<float> exr = read_image(dir / "a.exr", w, h, c);
  ASSERT_EQ(w, 64);
  ASSERT_EQ(h, 48);
  ASSERT_EQ(c, 4);
  EXPECT_EQ(exr, r.image.rgba);
  std::vector<float> png = read_image(dir / "a.png", w, h, c);
  ASSERT_EQ(png.size(), r.image.rgba.size());
  int translucent = 0;
  for (size_t p = 0; p < png.size(); p += 4) {
    float a = r.image.rgba[p + 3];
    EXPECT_NEAR(png[p + 3], a, 0.5 / 255 + 1e-6);
    if (a > 0.05f) {
      ++translucent;
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(png[p + k], std::min(1.0f, r.image.rgba[p + k] / a), 0.5 / 255 + 1e-5);
    }
  }
  EXPECT_GT(translucent, 50);
  fs::remove_all(dir);
}

TEST(ImageOutput, FailureLeavesNoFile) {
  Image image;
  image.width = image.height = 4;
  image.rgba.assign(64, 0.5f);
  fs::path dir = test::temp_dir("image_fail");
  EXPECT_THROW(write_image(image, (dir / "missing" / "a.png").string()), Error);
  EXPECT_THROW(write_image(image, (dir / "a.jpg").string()), Error);
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

#endif

TEST(CommandLine, RenderWritesImageAndStats) {
  fs::path dir = test::temp_dir("cli_render");
  auto r = test::run_cli("render --demo --size 64x48 --threads 2 -o '" + (dir / "d.png").string() +
                         "' --stats-json '" + (dir / "s.json").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(fs::exists(dir / "d.png"));
  std::ifstream in(dir / "s.json");
  std::string json((std::istreambuf_iterator<char>(in)), {});
  for (const char* key : {"width", "height", "active_pixels", "samples", "degenerate_pixels",
                          "fallback_pixels", "prep1_s", "prep2_s", "visibility_s", "raycast_s",
                          "total_s", "peak_rss_bytes"})
    EXPECT_NE(json.find(std::string("\"") + key + "\""), std::string::npos) << key;
  EXPECT_NE(json.find("\"width\": 64"), std::string::npos);
  fs::remove_all(dir);
}

TEST(CommandLine, BadOptionsFailWithoutWriting) {
  fs::path dir = test::temp_dir("cli_bad");
  std::string out = " -o '" + (dir / "x.png").string() + "'";
  for (const char* args : {"render --demo --size 0", "render --demo --view-dir 0,0,0",
                           "render --demo --view-dir 1,2", "render --demo --integrator foo",
                           "render --demo --max-alpha 2", "render --demo --tf /nonexistent/tf.txt",
                           "render --demo --scalar-range 3,1", "render"}) {
    auto r = test::run_cli(std::string(args) + out);
    EXPECT_NE(r.status, 0) << args << "\n" << r.output;
    EXPECT_FALSE(r.output.empty()) << args;
  }
  auto r = test::run_cli("render --demo -o '" + (dir / "x.jpg").string() + "'");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("x.jpg"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

TEST(CommandLine, OrbitReportsEveryFrame) {
  fs::path dir = test::temp_dir("cli_orbit");
  auto r = test::run_cli("orbit --demo --frames 3 --size 48 -o '" + (dir / "frames").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(fs::exists(dir / "frames" / ("frame_000" + std::to_string(k) + ".png")));
  EXPECT_NE(r.output.find("Prep.I"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tetcast

namespace tetcast {
namespace {

TEST(Render, LostPixelsTakeTheirNeighboursMean) {
  Image image;
  image.width = 3;
  image.height = 3;
  image.rgba.assign(36, 0.0f);
  for (int p = 0; p < 9; ++p)
    for (int k = 0; k < 4; ++k) image.rgba[4 * p + k] = float(p) / 10;
  std::vector<uint8_t> lost(9, 0);
  lost[4] = 1;  // the centre
  lost[0] = 1;  // a corner, whose neighbours include the lost centre
  fill_lost_pixels(image, lost);
  // Centre: mean of 1, 2, 3, 5, 6, 7, 8 (pixel 0 is lost too).
  EXPECT_NEAR(image.rgba[16], (1 + 2 + 3 + 5 + 6 + 7 + 8) / 70.0, 1e-6);
  // Corner: mean of pixels 1 and 3.
  EXPECT_NEAR(image.rgba[0], 0.2, 1e-6);
  EXPECT_FLOAT_EQ(image.rgba[4], 0.1f);  // others unchanged
}

}  // namespace
}  // namespace tetcast
