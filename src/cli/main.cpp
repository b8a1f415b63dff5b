// tetcast: the command line. Subcommands info, render, orbit, animate, convert.
#include <malloc.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>

#include <CLI/CLI.hpp>
#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "cli/animate.hpp"
#include "cli/progress_line.hpp"
#include "integration/shading.hpp"
#include "io/output_file.hpp"
#include "tetcast/report.hpp"
#include "scene/prepared_mesh.hpp"
#include "tetcast/tetcast.hpp"
#if TETCAST_HAVE_VERIFY
#include "verify/verify.hpp"
#endif

namespace {

using namespace tetcast;

// ---------------------------------------------------------------- options
// A number as given, for messages ("nan", "-1", "1e+30").
std::string number_text(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// An --isa value (already checked to be one of the names) that this CPU runs.
Isa parse_isa(const std::string& name) {
  const Isa chosen = isa_from_name(name).value_or(Isa::automatic);
  if (!isa_supported(chosen))
    throw Error("--isa " + name + ": this CPU does not support it (best here: " + isa_name(best_isa()) + ")");
  return chosen;
}

struct MeshArgs {
  std::string path;
  std::string q_file;
  std::string scalar;
  std::string cell_data = "exact";
  int time_step = -1;
  bool demo = false;
  std::string max_memory;  // --max-memory: empty = what the machine has available
  bool no_progress = false;  // --no-progress
  cli::ProgressLine* progress_line = nullptr;  // main's; null: no progress shown

  Progress progress() const { return progress_line ? progress_line->callback() : Progress{}; }

  // --max-memory in bytes: a number with an optional K, M, G or T (powers
  // of 1024); 0 when not given.
  uint64_t max_memory_bytes() const {
    if (max_memory.empty()) return 0;
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(max_memory, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    std::string unit = max_memory.substr(used);
    if (!unit.empty() && (unit.back() == 'B' || unit.back() == 'b')) unit.pop_back();
    if (unit.size() == 2 && (unit[1] == 'i' || unit[1] == 'I')) unit.pop_back();
    double scale = 1;
    if (unit.size() == 1) {
      const std::string units = "KMGT";
      const size_t k = units.find(char(std::toupper(static_cast<unsigned char>(unit[0]))));
      if (k != std::string::npos) scale = std::pow(1024.0, double(k + 1)), unit.clear();
    }
    if (used == 0 || !unit.empty() || !(v > 0) || !std::isfinite(v * scale) || v * scale >= 1.8e19)
      throw Error("--max-memory: '" + max_memory + "' is not a size (bytes, or a number with K, M, G or T)");
    return std::max<uint64_t>(1, uint64_t(v * scale));
  }

  LoadOptions load_options() const {
    LoadOptions o{scalar, q_file};
    o.cell_data = cell_data == "average" ? CellDataMode::average : CellDataMode::exact;
    o.time_step = time_step;
    o.max_memory = max_memory_bytes();
    o.progress = progress();
    return o;
  }
};

struct ViewArgs {
  std::string view_dir = "-1,-1,-1";
  std::string up;
  double zoom = 1;
  std::string size = "512";
  std::string transfer;
  std::string colormap;
  std::string integrator = "exact";
  std::string blend = "composite";
  std::string iso, iso_color;
  double iso_opacity = 1;
  // Shading (given only with --shade; defaults: tetcast/shading.hpp's, vtkVolumeProperty's).
  bool shade = false;
  std::optional<double> ambient, diffuse, specular, specular_power;
  std::string light_dir, normals, gradient_opacity;
  std::string scalar_range;
  std::optional<double> unit_distance;  // default: from the mesh (mesh_unit_distance)
  double max_alpha = 0.995;
  std::string background = "0,0,0,0";
  int threads = 0;
  std::string isa = "auto";
  // A camera placed in the scene (given --position), as vtkCamera's.
  std::string position, focal_point, view_up, clipping_range;
  double view_angle = 30;
  std::optional<double> parallel_scale;  // given: orthographic
};

void add_mesh_options(CLI::App* cmd, MeshArgs& m, bool positional = true) {
  if (positional)
    cmd->add_option("mesh", m.path,
                    "Mesh file of any format tetcast reads (chosen by its content), or a PLOT3D xyz grid");
  cmd->add_option("--q", m.q_file, "PLOT3D solution (q) file");
  cmd->add_option("--scalar", m.scalar,
                  "Array to render, NAME or NAME:x|y|z|N|magnitude (point or cell data; default: the "
                  "file's active scalars, else the first point array, else the first cell array), or a "
                  "PLOT3D quantity: density, pressure, energy, velocity-magnitude, momentum-x, "
                  "momentum-y, momentum-z");
  cmd->add_option("--cell-data", m.cell_data,
                  "Cell data: exact (constant in each cell) or average (to the points first, as "
                  "ParaView's Cell Data to Point Data)")
      ->check(CLI::IsMember({"exact", "average"}))->capture_default_str();
  cmd->add_option("--time-step", m.time_step, "Files with time steps: which one, from 0 (default: the last)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--demo", m.demo, "Use the built-in demo mesh instead of a file");
  cmd->add_option("--max-memory", m.max_memory,
                  "Memory reading the mesh and a frame may take, e.g. 8G, 512M or bytes (default: what the "
                  "machine has available); a file or frame estimated above it is refused before allocating");
  cmd->add_flag("--no-progress", m.no_progress,
                "Draw no progress line (drawn on standard error only when it is a terminal)");
}

void add_view_options(CLI::App* cmd, ViewArgs& v) {
  cmd->add_option("--view-dir", v.view_dir, "Direction the rays travel, X,Y,Z")->capture_default_str();
  cmd->add_option("--up", v.up, "Up vector X,Y,Z (default: +z or +y, least parallel to the view)");
  cmd->add_option("--zoom", v.zoom, "Zoom factor")->capture_default_str();
  cmd->add_option("--size", v.size, "Image size W or WxH")->capture_default_str();
  cmd->add_option("--tf", v.transfer,
                  "Transfer function file: lines 's r g b a', or ParaView colour-map JSON (RGBPoints, "
                  "optional opacity Points; without them the automatic opacity is used)");
  cmd->add_option("--colormap", v.colormap,
                  "Colours of the automatic transfer function (used without --tf): cool-to-warm "
                  "(default), viridis, inferno, rainbow, blackbody, jet, gray, or a ParaView name");
  const auto integrators = integrator_names();
  cmd->add_option("--integrator", v.integrator, "exact or paper")
      ->check(CLI::IsMember(std::vector<std::string>(integrators.begin(), integrators.end())))
      ->capture_default_str();
  const auto blends = blend_names();
  cmd->add_option("--blend", v.blend,
                  "How a ray's segments make its pixel: composite (emission-absorption, with the "
                  "integrator), maximum or minimum (the scalar's extreme along the ray), average (its "
                  "length-weighted mean), additive (emission without occlusion)")
      ->check(CLI::IsMember(std::vector<std::string>(blends.begin(), blends.end())))
      ->capture_default_str();
  cmd->add_option("--iso", v.iso,
                  "Isosurfaces at these values V[,V...] (data units, at most 16), drawn exactly in each tet: "
                  "with the volume (composite blend) or alone (--blend isosurface)");
  cmd->add_option("--iso-color", v.iso_color,
                  "R,G,B in [0,1] of every isosurface (default: the transfer function's colour at its value)");
  cmd->add_option("--iso-opacity", v.iso_opacity, "Opacity of the isosurfaces, in [0,1]")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_flag("--shade", v.shade,
                "Light the volume and the isosurfaces (Blinn-Phong, white light, a headlight unless "
                "--light-dir; normals from the scalar's gradient, turned to face the viewer)");
  cmd->add_option("--ambient", v.ambient, "With --shade: ambient coefficient, >= 0 (default 0, as VTK)");
  cmd->add_option("--diffuse", v.diffuse, "With --shade: diffuse coefficient, >= 0 (default 1, as VTK)");
  cmd->add_option("--specular", v.specular, "With --shade: specular coefficient, >= 0 (default 0, as VTK)");
  cmd->add_option("--specular-power", v.specular_power,
                  "With --shade: specular exponent, >= 0 (default 10, as VTK)");
  cmd->add_option("--light-dir", v.light_dir,
                  "With --shade: X,Y,Z, the world direction towards the light (default: a headlight)");
  const auto normals = normals_names();
  cmd->add_option("--normals", v.normals,
                  "Normals of --shade and magnitudes of --gradient-opacity: flat (each tet's gradient) or "
                  "smooth (the points' volume-weighted mean gradients, interpolated in the tet; default flat)")
      ->check(CLI::IsMember(std::vector<std::string>(normals.begin(), normals.end())));
  cmd->add_option("--gradient-opacity", v.gradient_opacity,
                  "G0:O0,G1:O1,... multiplies the volume's attenuation by a piecewise-linear function of "
                  "the gradient magnitude G (data units per world unit, ascending; O in [0,1]; constant "
                  "beyond the ends), as vtkVolumeProperty's gradient opacity");
  cmd->add_option("--scalar-range", v.scalar_range, "LO,HI mapped to [0,255] (default: data range)");
  cmd->add_option("--unit-distance", v.unit_distance,
                  "Attenuation is per this distance (default: bounding-box diagonal / cube root of the "
                  "cell count, as ParaView); a positive number");
  cmd->add_option("--max-alpha", v.max_alpha, "Early ray termination opacity; 1 disables")->capture_default_str();
  cmd->add_option("--background", v.background, "Background R,G,B,A in [0,1]")->capture_default_str();
  cmd->add_option("--threads", v.threads, "Worker threads (0 = all cores)")->capture_default_str();
  cmd->add_option("--position", v.position,
                  "Place the camera here, X,Y,Z (perspective; replaces --view-dir and --zoom)");
  cmd->add_option("--focal-point", v.focal_point, "With --position: where it looks (default: the mesh centre)");
  cmd->add_option("--view-up", v.view_up, "With --position: view-up X,Y,Z (default: +z or +y, least parallel)");
  cmd->add_option("--view-angle", v.view_angle, "With --position: vertical view angle, degrees")
      ->capture_default_str();
  cmd->add_option("--parallel-scale", v.parallel_scale,
                  "With --position: orthographic, half the image height in world units (positive)");
  cmd->add_option("--clipping-range", v.clipping_range,
                  "With --position: NEAR,FAR distances along the view (default: fitted to the mesh)");
  cmd->add_option("--isa", v.isa,
                  "Kernels: scalar (double-precision reference), auto (the widest this CPU has), "
                  "or one of the packet kernels' instruction sets")
      ->check(CLI::IsMember(isa_names()))->capture_default_str();
}

std::vector<double> parse_numbers(const std::string& text, size_t count, const std::string& what) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      size_t used = 0;
      out.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument("junk");
    } catch (const std::exception&) {
      throw Error(what + ": '" + text + "' is not a list of " + std::to_string(count) + " numbers");
    }
  }
  if (out.size() != count || !std::all_of(out.begin(), out.end(), [](double d) { return std::isfinite(d); }))
    throw Error(what + ": '" + text + "' is not a list of " + std::to_string(count) + " numbers");
  return out;
}

glm::dvec3 parse_vec3(const std::string& text, const std::string& what) {
  auto v = parse_numbers(text, 3, what);
  return {v[0], v[1], v[2]};
}

// --gradient-opacity G0:O0,G1:O1,...
std::vector<GradientOpacityPoint> parse_gradient_opacity(const std::string& text) {
  std::vector<GradientOpacityPoint> out;
  std::stringstream in(text);
  std::string item;
  const std::string form = "--gradient-opacity: '" + text + "' is not a list of MAGNITUDE:OPACITY pairs";
  while (std::getline(in, item, ',')) {
    const size_t colon = item.find(':');
    if (colon == std::string::npos) throw Error(form);
    const auto pair = parse_numbers(item.substr(0, colon) + "," + item.substr(colon + 1), 2, "--gradient-opacity");
    out.push_back({pair[0], pair[1]});
  }
  if (out.empty()) throw Error(form);
  return out;
}

// The shading options; the lighting settings need --shade.
Shading shading_options(const ViewArgs& v) {
  Shading s;
  const bool lighting_given = v.ambient || v.diffuse || v.specular || v.specular_power || !v.light_dir.empty();
  if (lighting_given && !v.shade)
    throw Error("--ambient, --diffuse, --specular, --specular-power and --light-dir need --shade");
  s.shade = v.shade;
  s.ambient = v.ambient.value_or(s.ambient);
  s.diffuse = v.diffuse.value_or(s.diffuse);
  s.specular = v.specular.value_or(s.specular);
  s.specular_power = v.specular_power.value_or(s.specular_power);
  if (!v.light_dir.empty()) s.light_dir = parse_vec3(v.light_dir, "--light-dir");
  if (!v.normals.empty()) s.normals = *parse_normals(v.normals);  // checked by the option
  if (!v.gradient_opacity.empty()) s.gradient_opacity = parse_gradient_opacity(v.gradient_opacity);
  if (!v.normals.empty() && !s.active()) throw Error("--normals needs --shade or --gradient-opacity");
  check_shading(s);  // names the setting that is wrong
  return s;
}

void parse_size(const std::string& text, Camera& cam) {
  size_t x = text.find_first_of("xX");
  auto parse_int = [&](const std::string& s) {
    try {
      size_t used = 0;
      int v = std::stoi(s, &used);
      if (used == s.size() && v > 0) return v;
    } catch (const std::exception&) {
    }
    throw Error("--size: '" + text + "' is not W or WxH with positive integers");
  };
  if (x == std::string::npos) {
    cam.width = cam.height = parse_int(text);
  } else {
    cam.width = parse_int(text.substr(0, x));
    cam.height = parse_int(text.substr(x + 1));
  }
}

RenderOptions make_render_options(const ViewArgs& v) {
  RenderOptions o;
  o.camera.view_dir = parse_vec3(v.view_dir, "--view-dir");
  if (!v.up.empty()) o.camera.up = parse_vec3(v.up, "--up");
  o.camera.zoom = v.zoom;
  parse_size(v.size, o.camera);
  if (!v.position.empty()) {
    SceneCamera c;
    c.position = parse_vec3(v.position, "--position");
    c.view_angle = v.view_angle;
    if (v.parallel_scale) {
      if (!(*v.parallel_scale > 0) || !std::isfinite(*v.parallel_scale))
        throw Error("--parallel-scale must be a positive number (half the image height), got " +
                    number_text(*v.parallel_scale));
      c.parallel = true;
      c.parallel_scale = *v.parallel_scale;
    }
    if (!v.clipping_range.empty()) {
      auto r = parse_numbers(v.clipping_range, 2, "--clipping-range");
      c.clipping_range = std::make_pair(r[0], r[1]);
    }
    o.camera.scene = c;  // focal point and view-up: apply_camera_defaults
  } else if (!v.focal_point.empty() || !v.view_up.empty() || !v.clipping_range.empty() ||
             v.parallel_scale) {
    throw Error("--focal-point, --view-up, --parallel-scale and --clipping-range need --position");
  }
  if (!v.transfer.empty() && !v.colormap.empty())
    throw Error("give --tf or --colormap, not both (--colormap colours the automatic transfer function)");
  // Bad colour map names and files fail before the mesh is read.
  if (!v.colormap.empty()) builtin_colormap(v.colormap);
  if (!v.transfer.empty()) {
    if (is_json_file(v.transfer)) load_colormap_json(v.transfer);
    else o.transfer = TransferFunction::load(v.transfer);
  }
  o.integrator = *parse_integrator(v.integrator);  // checked by the option
  o.blend = *parse_blend(v.blend);                 // checked by the option
  if (!v.iso.empty()) {
    const size_t n = size_t(std::count(v.iso.begin(), v.iso.end(), ',')) + 1;
    if (n > kMaxIsoValues)
      throw Error("--iso: at most " + std::to_string(kMaxIsoValues) + " values, got " + std::to_string(n));
    o.iso_values = parse_numbers(v.iso, n, "--iso");
  }
  if (!v.iso_color.empty()) {
    auto c = parse_numbers(v.iso_color, 3, "--iso-color");
    o.iso_color = glm::dvec3(c[0], c[1], c[2]);
  }
  o.iso_opacity = v.iso_opacity;
  if (o.blend == BlendMode::isosurface && o.iso_values.empty())
    throw Error("--blend isosurface needs --iso values");
  o.shading = shading_options(v);
  if (!v.scalar_range.empty()) {
    auto r = parse_numbers(v.scalar_range, 2, "--scalar-range");
    if (!(r[0] < r[1])) throw Error("--scalar-range: LO must be below HI, got '" + v.scalar_range + "'");
    o.scalar_range = std::make_pair(r[0], r[1]);
  }
  if (v.unit_distance) {
    if (!(*v.unit_distance > 0) || !std::isfinite(*v.unit_distance))
      throw Error("--unit-distance must be a positive number, got " + number_text(*v.unit_distance));
    o.unit_distance = *v.unit_distance;
  }
  o.max_alpha = v.max_alpha;
  auto bg = parse_numbers(v.background, 4, "--background");
  o.background = {bg[0], bg[1], bg[2], bg[3]};
  o.threads = v.threads;
  o.isa = parse_isa(v.isa);
  return o;
}

// ------------------------------------------------------------------ mesh
// A prepared mesh and the warnings of the command line beside the
// library's (printed once, and in `tetcast info`'s JSON).
struct LoadedMesh {
  std::shared_ptr<const PreparedMesh> prepared;
  std::vector<std::string> own_warnings;
};

TetMesh read_mesh(const MeshArgs& m) {
  (void)m.max_memory_bytes();  // a bad --max-memory is refused with --demo too
  if (m.demo) {
    if (!m.path.empty()) throw Error("give either a mesh file or --demo, not both");
    return make_demo_mesh();
  }
  if (m.path.empty()) throw Error("no mesh given (a file, or --demo)");
  return load_mesh(m.path, m.load_options());
}

LoadedMesh load_and_prepare(const MeshArgs& m, int threads) {
  TetMesh mesh = read_mesh(m);
  LoadedMesh out;
  if (m.time_step >= 0 && mesh.origin.times.empty() && !m.demo)
    out.own_warnings.push_back(mesh.source + ": the file has no time steps; --time-step is ignored");
  // The reader's warnings first: they still appear when preparing fails.
  for (const std::string& w : mesh.origin.warnings) std::cerr << "tetcast: warning: " << w << "\n";
  out.prepared = prepare(std::move(mesh), PrepareOptions{threads, m.progress()});
  std::vector<std::string> later = mesh_info(*out.prepared).warnings;
  later.insert(later.end(), out.own_warnings.begin(), out.own_warnings.end());
  for (const std::string& w : later) std::cerr << "tetcast: warning: " << w << "\n";
  return out;
}

double mesh_unit_distance(const LoadedMesh& lm) { return mesh_unit_distance(*lm.prepared); }

// The transfer function and unit distance that depend on the mesh: the
// automatic opacity (without --tf, or from a JSON colour map without
// opacity points) and the default unit distance (without --unit-distance).
// A scene camera looks at the mesh centre unless told otherwise; its
// view-up is +z, or +y when the view is closer to parallel to z.
void apply_camera_defaults(RenderOptions& o, const ViewArgs& v, const Bounds& b) {
  if (!o.camera.scene) return;
  SceneCamera& c = *o.camera.scene;
  c.focal_point = v.focal_point.empty()
                      ? glm::dvec3(0.5 * (b.lo[0] + b.hi[0]), 0.5 * (b.lo[1] + b.hi[1]), 0.5 * (b.lo[2] + b.hi[2]))
                      : parse_vec3(v.focal_point, "--focal-point");
  if (!v.view_up.empty()) {
    c.view_up = parse_vec3(v.view_up, "--view-up");
  } else {
    const glm::dvec3 d = c.focal_point - c.position;
    c.view_up = std::abs(d.z) <= std::abs(d.y) ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
  }
}

void apply_mesh_defaults(RenderOptions& o, const ViewArgs& v, const LoadedMesh& lm) {
  apply_camera_defaults(o, v, mesh_info(*lm.prepared).bounds);
  const double unit = mesh_unit_distance(lm);
  if (!v.unit_distance) o.unit_distance = unit;
  auto automatic = [&](const ColorMap& colors) { return mesh_transfer_function(*lm.prepared, colors, o.scalar_range); };
  if (v.transfer.empty()) {
    o.transfer = automatic(builtin_colormap(v.colormap.empty() ? "cool-to-warm" : v.colormap));
  } else if (is_json_file(v.transfer)) {
    ColorMap map = load_colormap_json(v.transfer);
    o.transfer = map.opacity.empty() ? automatic(map) : TransferFunction::from_colormap(map);
  }  // else the text file make_render_options read
}

// -------------------------------------------------------------- commands
int run_info(const MeshArgs& m) {
  LoadedMesh lm = load_and_prepare(m, 0);
  // Memory at render time for the default view, measured under the same
  // --max-memory.
  std::cout << mesh_info_json(*lm.prepared, lm.own_warnings, m.max_memory_bytes());
  return 0;
}

int run_render(const MeshArgs& m, const ViewArgs& v, const std::string& out, const std::string& stats_path) {
  // Bad output paths fail before the mesh is read.
  check_image_extension(out);
  check_output_path(out);
  if (!stats_path.empty()) check_output_path(stats_path);
  RenderOptions opt = make_render_options(v);
  opt.max_memory = m.max_memory_bytes();
  opt.progress = m.progress();
  LoadedMesh lm = load_and_prepare(m, opt.threads);
  apply_mesh_defaults(opt, v, lm);
  const PreparedMesh& pm = *lm.prepared;
  RenderResult r = render(pm, opt);
  // Both files written in full before either is put in place: a failed
  // --stats-json leaves no image, and a failed image no statistics.
  OutputFile image(out);
  image.write(encode_image(r.image, out));
  std::optional<OutputFile> stats;
  if (!stats_path.empty()) {
    stats.emplace(stats_path);
    stats->write(render_stats_json(r.stats, mesh_info(pm), opt.unit_distance) + "\n");
  }
  image.commit();
  if (stats) stats->commit();
  std::cerr << "tetcast: wrote " << out << " (" << r.stats.width << "x" << r.stats.height << ", "
            << r.stats.active_pixels << " active pixels, " << r.stats.samples << " samples, "
            << number_text(r.stats.total_s) << " s)\n";
  return 0;
}

// Rotates `dir` about `axis` by `angle` radians.
glm::dvec3 rotate_about(const glm::dvec3& dir, const glm::dvec3& axis, double angle) {
  glm::dmat4 rot = glm::rotate(glm::dmat4(1.0), angle, glm::normalize(axis));
  return glm::dvec3(rot * glm::dvec4(dir, 0.0));
}

int run_orbit(const MeshArgs& m, const ViewArgs& v, int frames, const std::string& dir,
              const std::string& stats_path) {
  if (frames <= 0) throw Error("--frames must be positive");
  if (!stats_path.empty()) check_output_path(stats_path);
  RenderOptions opt = make_render_options(v);
  opt.max_memory = m.max_memory_bytes();
  LoadedMesh lm = load_and_prepare(m, opt.threads);
  apply_mesh_defaults(opt, v, lm);
  const PreparedMesh& pm = *lm.prepared;
  MeshInfo info = mesh_info(pm);
  std::filesystem::create_directories(dir);
  glm::dvec3 view = glm::normalize(opt.camera.view_dir);
  glm::dvec3 axis = opt.camera.up ? *opt.camera.up
                                  : (std::abs(view.z) <= std::abs(view.y) ? glm::dvec3(0, 0, 1)
                                                                          : glm::dvec3(0, 1, 0));
  opt.camera.up = axis;
  std::printf("Prep.I %.4f s  (%llu tets)\n", prepare_seconds(pm), (unsigned long long)info.tets);
  std::printf("%5s %9s %10s %9s %9s %9s %9s %6s %6s\n", "frame", "active", "samples", "prep2_s",
              "visib_s", "raycast_s", "total_s", "degen", "fallbk");
  std::string all = "[\n";
  const std::optional<SceneCamera> scene = opt.camera.scene;
  if (scene) axis = scene->view_up;
  for (int k = 0; k < frames; ++k) {
    opt.camera.view_dir = rotate_about(view, axis, 2 * M_PI * k / frames);
    if (scene)  // the camera goes round the focal point
      opt.camera.scene->position =
          scene->focal_point + rotate_about(scene->position - scene->focal_point, axis, 2 * M_PI * k / frames);
    RenderResult r = render(pm, opt);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04d.png", k);
    write_image(r.image, (std::filesystem::path(dir) / name).string());
    const RenderStats& s = r.stats;
    std::printf("%5d %9llu %10llu %9.4f %9.4f %9.4f %9.4f %6llu %6llu\n", k,
                (unsigned long long)s.active_pixels, (unsigned long long)s.samples, s.prep2_s,
                s.visibility_s, s.raycast_s, s.total_s, (unsigned long long)s.degenerate_pixels,
                (unsigned long long)s.fallback_pixels);
    all += render_stats_json(s, info, opt.unit_distance, "  ") + (k + 1 < frames ? ",\n" : "\n");
  }
  all += "]\n";
  if (!stats_path.empty()) write_file(stats_path, all);
  return 0;
}

int run_convert(const MeshArgs& m, const std::string& out) {
  // A bad output fails before the mesh is read.
  std::string ext = std::filesystem::path(out).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext != ".vtk")
    throw Error(out + ": convert writes legacy VTK; the output must end in .vtk");
  check_output_path(out);
  TetMesh mesh = read_mesh(m);
  for (const std::string& w : mesh.origin.warnings) std::cerr << "tetcast: warning: " << w << "\n";
  validate_mesh(mesh);
  write_vtk(mesh, out);
  std::cerr << "tetcast: wrote " << out << " (" << mesh.point_count() << " points, "
            << mesh.tet_count() << " tets)\n";
  return 0;
}

#if TETCAST_HAVE_VERIFY
// Compares the mesh's pixel lists with Embree's hits and sampled pixels
// with the brute force, over axis, diagonal and random views; the exit
// status says whether everything agreed.
int run_verify(const MeshArgs& m, const verify::VerifyOptions& options) {
  TetMesh mesh = read_mesh(m);
  for (const std::string& w : mesh.origin.warnings) std::cerr << "tetcast: warning: " << w << "\n";
  auto pm = prepare(std::move(mesh));
  const auto reports = verify::verify_views(*pm, options);
  std::cout << verify::format_table(reports);
  return verify::all_agree(reports) ? 0 : 3;
}
#endif

// `animate` (animate.cpp) with this file's options and defaults.
int run_animate(const MeshArgs& m, const ViewArgs& v, const cli::AnimateArgs& args) {
  if (m.demo) throw Error("animate needs a file with time steps, not --demo");
  if (m.path.empty()) throw Error("no mesh given");
  if (m.time_step >= 0) throw Error("animate takes --time-steps, not --time-step");
  cli::AnimateContext c;
  c.path = m.path;
  c.load = m.load_options();
  c.load.progress = nullptr;  // animate draws its own bar, by steps
  c.selection = {m.scalar, c.load.cell_data};
  c.options = make_render_options(v);
  c.options.max_memory = m.max_memory_bytes();
  c.range_given = c.options.scalar_range.has_value();
  c.apply_defaults = [&](RenderOptions& o, const std::shared_ptr<const PreparedMesh>& pm) {
    LoadedMesh lm;
    lm.prepared = pm;
    apply_mesh_defaults(o, v, lm);
  };
  c.stats_json = [](const RenderStats& s, const MeshInfo& i, double unit) { return render_stats_json(s, i, unit); };
  c.write_text = [](const std::string& path, const std::string& text) { write_file(path, text); };
  return cli::run_animate(c, args);
}

}  // namespace

int main(int argc, char** argv) {
  // Large arrays in their own mappings, so that freeing one returns its
  // memory at once. glibc's default raises this threshold to the size of
  // the last large block freed (up to 32 MiB), after which the reader's and
  // the split's transient arrays stay in the heap and add to the peak
  // (6.5 M-tet grid: 558 -> 532 MB).
  mallopt(M_MMAP_THRESHOLD, 8 << 20);
  // Beyond the file size limit a write fails with EFBIG, reported like a
  // full disk, instead of the signal ending the process mid-file.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"tetcast: ray casting of scalar fields on tetrahedral meshes"};
  app.require_subcommand(1);

  MeshArgs mesh_args;
  ViewArgs view_args;
  std::string out, stats_path;
  int frames = 36;

  auto* info = app.add_subcommand("info", "Print mesh facts as JSON");
  add_mesh_options(info, mesh_args);

  auto* render_cmd = app.add_subcommand("render", "Render one view to an image (.png or .exr)");
  add_mesh_options(render_cmd, mesh_args);
  add_view_options(render_cmd, view_args);
  render_cmd->add_option("-o,--output", out, "Output image (.png or .exr)")->required();
  render_cmd->add_option("--stats-json", stats_path, "Write the frame's statistics as JSON");

  auto* orbit = app.add_subcommand("orbit", "Render views around the up axis, timing every stage");
  add_mesh_options(orbit, mesh_args);
  add_view_options(orbit, view_args);
  orbit->add_option("--frames", frames, "Number of views")->capture_default_str();
  orbit->add_option("-o,--output", out, "Output folder for frame_NNNN.png")->required();
  orbit->add_option("--stats-json", stats_path, "Write every frame's statistics as a JSON array");

  cli::AnimateArgs animate_args;
  auto* animate = app.add_subcommand(
      "animate", "Render one frame per time step (a .pvd, a numbered file series, or a file's own steps), "
                 "keeping the preparation while only the values change");
  add_mesh_options(animate, mesh_args);
  add_view_options(animate, view_args);
  animate->add_option("--time-steps", animate_args.time_steps, "Steps to render: all, A:B or A:B:S (B included)")
      ->capture_default_str();
  animate->add_flag("--range-per-step", animate_args.range_per_step,
                    "Map each step's own scalar range (default: one range over all rendered steps)");
  animate->add_option("-o,--output", animate_args.output_dir, "Output folder for frame_NNNN.png")->required();
  animate->add_option("--stats-json", animate_args.stats_path,
                      "Write each step's read, update and frame times and statistics as a JSON array");

  auto* convert = app.add_subcommand("convert", "Write the tetrahedral mesh as binary legacy VTK");
  add_mesh_options(convert, mesh_args);
  convert->add_option("-o,--output", out, "Output .vtk file")->required();

#if TETCAST_HAVE_VERIFY
  verify::VerifyOptions verify_options;
  std::string verify_isa = "auto";
  auto* verify_cmd = app.add_subcommand(
      "verify", "Check tetcast on this mesh against Embree's boundary hits and a brute-force ray caster");
  add_mesh_options(verify_cmd, mesh_args);
  verify_cmd->add_option("--random-views", verify_options.random_views, "Random views besides the axes and diagonals")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  verify_cmd->add_option("--samples", verify_options.samples, "Pixels per view compared with the brute force")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  verify_cmd->add_option("--seed", verify_options.seed, "Seed of the random views and samples")->capture_default_str();
  verify_cmd->add_option("--isa", verify_isa, "Kernels of the rendered image: scalar, auto or a packet instruction set")
      ->check(CLI::IsMember(isa_names()))->capture_default_str();
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  cli::ProgressLine progress_line(!mesh_args.no_progress && !*animate);
  mesh_args.progress_line = &progress_line;
  try {
    if (*info) return run_info(mesh_args);
    if (*render_cmd) return run_render(mesh_args, view_args, out, stats_path);
    if (*orbit) return run_orbit(mesh_args, view_args, frames, out, stats_path);
    if (*animate) return run_animate(mesh_args, view_args, animate_args);
    if (*convert) return run_convert(mesh_args, out);
#if TETCAST_HAVE_VERIFY
    if (*verify_cmd) {
      verify_options.isa = parse_isa(verify_isa);
      return run_verify(mesh_args, verify_options);
    }
#endif
  } catch (const std::exception& e) {
    progress_line.clear();
    std::cerr << "tetcast: error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
