// tetcast verify: the views, the two comparisons and the table.
#include "verify/verify.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <span>
#include <sstream>

#include <glm/geometric.hpp>

#include "scene/prepared_mesh.hpp"
#include "verify/brute_force.hpp"
#include "verify/embree_scene.hpp"
#include "view/view_transform.hpp"
#include "visibility/visibility.hpp"

namespace tetcast::verify {
namespace {

// Pixels with a triangle edge this close (in pixels) are left to Embree's
// rounding: its vertices are rounded to float (~4e-6 pixel at 100 pixels).
constexpr double kAmbiguous = 1e-5;

double segment_distance(double px, double py, double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
  const double t = len2 > 0 ? std::clamp(((px - ax) * dx + (py - ay) * dy) / len2, 0.0, 1.0) : 0;
  return std::hypot(px - (ax + t * dx), py - (ay + t * dy));
}

double edge_distance(const ScreenPoints& sp, const uint32_t* v, double px, double py) {
  double d = INFINITY;
  for (int k = 0; k < 3; ++k) {
    const uint32_t a = v[k], b = v[(k + 1) % 3];
    d = std::min(d, segment_distance(px, py, sp.x[a], sp.y[a], sp.x[b], sp.y[b]));
  }
  return d;
}

uint32_t prim_of(const EmbreeScene& scene, uint32_t face) {
  const auto& f = scene.faces();
  return uint32_t(std::lower_bound(f.begin(), f.end(), face) - f.begin());
}

std::string describe(int i, int j, std::span<const PixelEntry> list, const std::vector<EmbreeHit>& front,
                     const EmbreeScene& scene) {
  std::ostringstream s;
  s.precision(10);
  s << "pixel (" << i << "," << j << "): tetcast";
  for (const PixelEntry& e : list) s << " [face " << e.face << " z " << e.depth << "]";
  s << " | Embree";
  for (const EmbreeHit& h : front) s << " [face " << scene.faces()[h.prim] << " z " << h.depth << "]";
  return s.str();
}

struct Frame {
  ViewFrame frame;
  ScreenPoints screen;
  PixelLists lists;
};

void compare_pixel(const Frame& d, const EmbreeScene& scene, int i, int j, double depth_tol, VisibilityTally& t) {
  const double px = i + 0.5, py = j + 0.5;
  std::span<const PixelEntry> list = d.lists.at(i, j);
  const std::vector<EmbreeHit> all = scene.hits(px, py);
  ++t.pixels;
  t.active += !list.empty();
  bool ambiguous = false;
  for (const EmbreeHit& h : all) {
    const uint32_t* v = scene.vertices(h.prim);
    ambiguous |= edge_distance(d.screen, v, px, py) < kAmbiguous;
    // Embree's Ng is (v1 - v0) x (v2 - v0); its sign says the ray enters.
    const double nz = (d.screen.x[v[1]] - d.screen.x[v[0]]) * (d.screen.y[v[2]] - d.screen.y[v[0]]) -
                      (d.screen.y[v[1]] - d.screen.y[v[0]]) * (d.screen.x[v[2]] - d.screen.x[v[0]]);
    if (!ambiguous && h.front != (nz < 0)) t.fail("Embree's normal sign disagrees with (v1-v0)x(v2-v0) at a clear hit");
  }
  for (const PixelEntry& e : list)
    ambiguous |= edge_distance(d.screen, scene.vertices(prim_of(scene, e.face)), px, py) < kAmbiguous;
  if (ambiguous) {
    ++t.ambiguous;
    return;
  }
  std::vector<EmbreeHit> front;
  std::copy_if(all.begin(), all.end(), std::back_inserter(front), [](const EmbreeHit& h) { return h.front; });
  bool same = front.size() == list.size();
  for (size_t k = 0; same && k < list.size(); ++k) {
    const double err = std::abs(front[k].depth - list[k].depth);
    t.max_depth_error = std::max(t.max_depth_error, err);
    same = scene.faces()[front[k].prim] == list[k].face && err <= depth_tol;
  }
  t.entries += list.size();
  if (!same) t.fail(describe(i, j, list, front, scene));
}

Camera view_camera(glm::dvec3 dir, int size) {
  Camera c;
  c.view_dir = dir;
  c.width = c.height = size;
  // Along an axis, +z or +y as up would be parallel: take another axis.
  if (dir.x == 0 && dir.y == 0) c.up = glm::dvec3(0, 1, 0);
  return c;
}

}  // namespace

void VisibilityTally::fail(const std::string& what) {
  ++mismatches;
  if (examples.size() < 4) examples.push_back(what);
}

VisibilityTally compare_visibility(const PreparedMesh& pm, const Camera& camera) {
  Frame d;
  d.frame = make_view_frame(camera, pm.bounds);
  transform_points(pm.mesh, pm.point_scalars(), pm.cell_scalars(), d.frame, pm.scalar_min, pm.scalar_max, d.screen);
  build_pixel_lists(pm, d.screen, d.frame.width, d.frame.height, d.lists);
  const EmbreeScene scene(pm, d.screen);
  const auto [zlo, zhi] = std::minmax_element(d.screen.z.begin(), d.screen.z.end());
  const double depth_tol = 1e-4 * (d.screen.z.empty() ? 1 : *zhi - *zlo);
  VisibilityTally t;
  for (int j = 0; j < d.frame.height; ++j)
    for (int i = 0; i < d.frame.width; ++i) compare_pixel(d, scene, i, j, depth_tol, t);
  return t;
}

SampleTally compare_samples(const PreparedMesh& pm, const RenderOptions& o, const Image& image, int samples,
                            uint64_t seed, double tolerance) {
  const ViewFrame frame = make_view_frame(o.camera, pm.bounds);
  double lo = pm.scalar_min, hi = pm.scalar_max;
  if (o.scalar_range) std::tie(lo, hi) = *o.scalar_range;
  const BruteForce bf(pm, frame, lo, hi);
  std::vector<uint32_t> covered;
  for (uint32_t p = 0; p < uint32_t(image.width * image.height); ++p)
    if (image.rgba[4 * p + 3] > o.background.a + 1e-6) covered.push_back(p);
  std::mt19937_64 rng(seed);
  std::shuffle(covered.begin(), covered.end(), rng);
  covered.resize(std::min(covered.size(), size_t(std::max(samples, 0))));
  SampleTally t;
  for (uint32_t p : covered) {
    const int i = int(p % uint32_t(image.width)), j = int(p / uint32_t(image.width));
    float ref[4];
    reference_pixel(bf, o, i + 0.5, j + 0.5, ref);
    double d = 0;
    for (int c = 0; c < 4; ++c) d = std::max(d, double(std::abs(ref[c] - image.pixel(i, j)[c])));
    t.max_difference = std::max(t.max_difference, d);
    ++t.sampled;
    t.mismatches += d > tolerance;
  }
  return t;
}

std::vector<ViewReport> verify_views(const PreparedMesh& pm, const VerifyOptions& opt) {
  std::vector<std::pair<std::string, Camera>> views;
  const char* axis_names[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  for (int a = 0; a < 6; ++a) {
    glm::dvec3 dir(0);
    dir[a / 2] = a % 2 ? -1 : 1;
    views.emplace_back(axis_names[a], view_camera(dir, a % 2 ? 97 : 96));
  }
  for (int d = 0; d < 8; ++d) {
    const glm::dvec3 dir(d & 1 ? -1 : 1, d & 2 ? -1 : 1, d & 4 ? -1 : 1);
    std::ostringstream name;
    name << "diagonal (" << dir.x << "," << dir.y << "," << dir.z << ")";
    views.emplace_back(name.str(), view_camera(dir, d % 2 ? 96 : 97));
  }
  std::mt19937_64 rng(opt.seed);
  std::normal_distribution<double> normal;
  for (int r = 0; r < opt.random_views; ++r) {
    glm::dvec3 dir;
    do dir = {normal(rng), normal(rng), normal(rng)};
    while (glm::length(dir) < 1e-3);
    Camera c = view_camera(dir, 80 + int(rng() % 48));
    c.zoom = 1 + double(rng() % 1000) / 1000;
    views.emplace_back("random " + std::to_string(r + 1), c);
  }
  std::vector<ViewReport> reports;
  for (auto& [name, camera] : views) {
    ViewReport rep;
    rep.name = name;
    rep.camera = camera;
    rep.visibility = compare_visibility(pm, camera);
    RenderOptions o;
    o.camera = camera;
    o.isa = opt.isa;
    const RenderResult r = render(pm, o);
    rep.stats = r.stats;
    const double tolerance = r.stats.isa == std::string("scalar") ? 1e-5 : 2e-3;  // double, or float packets
    rep.samples = compare_samples(pm, o, r.image, opt.samples, opt.seed + reports.size(), tolerance);
    reports.push_back(std::move(rep));
  }
  return reports;
}

bool all_agree(const std::vector<ViewReport>& reports) {
  for (const ViewReport& r : reports)
    if (r.visibility.mismatches || r.samples.mismatches || r.stats.lost_pixels) return false;
  return true;
}

std::string format_table(const std::vector<ViewReport>& reports) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line, "%-24s %7s %7s %8s %6s %10s %7s %6s %10s %6s %6s %6s %5s\n", "view", "pixels",
                "active", "entries", "ambig", "list_miss", "depth", "sampled", "max_diff", "degen", "fallbk", "redone",
                "lost");
  out << line;
  ViewReport total;
  for (const ViewReport& r : reports) {
    const VisibilityTally& v = r.visibility;
    std::snprintf(line, sizeof line, "%-24s %7llu %7llu %8llu %6llu %10llu %7.1e %6llu %10.2e %6llu %6llu %6llu %5llu\n",
                  r.name.c_str(), (unsigned long long)v.pixels, (unsigned long long)v.active,
                  (unsigned long long)v.entries, (unsigned long long)v.ambiguous, (unsigned long long)v.mismatches,
                  v.max_depth_error, (unsigned long long)r.samples.sampled, r.samples.max_difference,
                  (unsigned long long)r.stats.degenerate_pixels, (unsigned long long)r.stats.fallback_pixels,
                  (unsigned long long)r.stats.redone_pixels, (unsigned long long)r.stats.lost_pixels);
    out << line;
    for (const std::string& e : v.examples) out << "    list mismatch: " << e << "\n";
    if (r.samples.mismatches)
      out << "    " << r.samples.mismatches << " sampled pixels differ from the brute force beyond the tolerance\n";
  }
  out << (all_agree(reports) ? "verify: every view agrees with Embree and the brute force\n"
                             : "verify: MISMATCHES (see above)\n");
  return out.str();
}

}  // namespace tetcast::verify
