// One frame: Prep.II (the view transform and the near zone), visibility
// and ray casting, each stage timed, in the caller's arrays or its own.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "memory/memory_limit.hpp"
#include "image/lost_pixels.hpp"
#include "render/cast.hpp"
#include "render/execution.hpp"
#include "render/isa_choice.hpp"
#include "render/ray_params.hpp"
#include "tetcast/error.hpp"

namespace tetcast {

RayParams ray_params(const RenderOptions& options, const IsoSurfaces* iso, const ShadingFrame* shading) {
  return {&options.transfer, options.integrator, options.blend, 1 / options.unit_distance,
          options.max_alpha, iso, shading};
}

std::unique_ptr<const ShadingFrame> shading_frame(const PreparedMesh& pm, const RenderOptions& options,
                                                  bool packets) {
  if (!options.shading.active()) return nullptr;
  if (!pm.cell_scalars().empty())
    throw Error("shading needs point data: '" + pm.scalar_name() +
                "' is cell data, constant in each cell, and has no gradient (render it with --cell-data average, "
                "or without shading)");
  const bool smooth = options.shading.normals == Normals::smooth;
  return std::make_unique<const ShadingFrame>(pm.mesh, pm.point_scalars(), options.shading, !packets,
                                              smooth ? pm.kept_point_gradients() : std::span<const double>());
}

IsoSurfaces iso_surfaces(const RenderOptions& o, double lo, double hi) {
  IsoSurfaces iso;
  const double scale = hi > lo ? 255 / (hi - lo) : 0;
  for (double v : o.iso_values) {
    const double s = (v - lo) * scale;
    const ColorAttenuation at = o.transfer.at(s);
    const glm::dvec3 c = o.iso_color ? *o.iso_color : glm::dvec3(at.r, at.g, at.b);
    const double a = o.iso_opacity;
    iso.s.push_back(s);
    iso.color.push_back({c.r * a, c.g * a, c.b * a, a});
  }
  return iso;
}

namespace {

// Screen Z of the output depth to window depth, 1 where never reached.
std::vector<float> window_depths(const ViewFrame& f, const DepthOut& depth) {
  std::vector<float> out(depth.z.size(), 1.0f);
  tbb::parallel_for(0, f.height, [&](int j) {
    for (int i = 0; i < f.width; ++i) {
      const size_t p = size_t(j) * f.width + i;
      const double z = depth.z[p];
      if (std::isfinite(z)) out[p] = float(std::clamp(f.window_depth(i + 0.5, j + 0.5, z), 0.0, 1.0));
    }
  });
  return out;
}

void check_options(const RenderOptions& o) {
  if (!(o.unit_distance > 0) || !std::isfinite(o.unit_distance))
    throw Error("unit distance must be positive");
  if (!(o.max_alpha > 0 && o.max_alpha <= 1)) throw Error("max alpha must be in (0, 1]");
  for (int k = 0; k < 4; ++k)
    if (!(o.background[k] >= 0 && o.background[k] <= 1))
      throw Error("background components must be in [0, 1]");
  if (o.depth_opacity && !(*o.depth_opacity >= 0 && *o.depth_opacity <= 1))
    throw Error("depth opacity must be in [0, 1]");
  if (o.scalar_range && !(o.scalar_range->first < o.scalar_range->second))
    throw Error("scalar range must have LO < HI");
  if (o.iso_values.size() > kMaxIsoValues)
    throw Error("at most " + std::to_string(kMaxIsoValues) + " iso values, got " +
                std::to_string(o.iso_values.size()));
  for (double v : o.iso_values)
    if (!std::isfinite(v)) throw Error("iso values must be finite numbers");
  if (o.blend == BlendMode::isosurface && o.iso_values.empty())
    throw Error("the isosurface blend needs iso values");
  if (!o.iso_values.empty() && o.blend != BlendMode::composite && o.blend != BlendMode::isosurface)
    throw Error(std::string("iso values go with the composite or isosurface blend, not ") + blend_name(o.blend));
  if (!(o.iso_opacity >= 0 && o.iso_opacity <= 1)) throw Error("iso opacity must be in [0, 1]");
  if (o.iso_color)
    for (int k = 0; k < 3; ++k)
      if (!((*o.iso_color)[k] >= 0 && (*o.iso_color)[k] <= 1)) throw Error("iso colour components must be in [0, 1]");
  if (o.shading.active()) {
    check_shading(o.shading);
    if (o.blend != BlendMode::composite && o.blend != BlendMode::isosurface)
      throw Error(std::string("shading and gradient opacity go with the composite or isosurface blend, not ") +
                  blend_name(o.blend));
  }
}

}  // namespace

// One frame's arrays for each path, and whether a render is using them.
struct detail::FrameArrays {
  ScreenLists<float> packets;
  ScreenLists<double> scalar;
  std::atomic<bool> busy{false};
  uint64_t room() const { return packets.room() + scalar.room(); }
};

FrameBuffers::FrameBuffers() : arrays_(std::make_unique<detail::FrameArrays>()) {}
FrameBuffers::~FrameBuffers() = default;
FrameBuffers::FrameBuffers(FrameBuffers&&) noexcept = default;
FrameBuffers& FrameBuffers::operator=(FrameBuffers&&) noexcept = default;

namespace {

// The arrays for one user at a time: `arrays` is null where there are none
// or another holds them.
struct ArraysClaim {
  detail::FrameArrays* arrays;
  explicit ArraysClaim(detail::FrameArrays* a) : arrays(a && !a->busy.exchange(true) ? a : nullptr) {}
  ~ArraysClaim() {
    if (arrays) arrays->busy = false;
  }
  ArraysClaim(const ArraysClaim&) = delete;
  ArraysClaim& operator=(const ArraysClaim&) = delete;
};

}  // namespace

uint64_t FrameBuffers::bytes() const {
  const ArraysClaim claim(arrays_.get());
  return claim.arrays ? claim.arrays->room() : 0;
}

bool FrameBuffers::release() {
  const ArraysClaim claim(arrays_.get());
  if (!claim.arrays) return false;
  claim.arrays->packets = {};
  claim.arrays->scalar = {};
  return true;
}


namespace {

void check_frame_memory(const PreparedMesh& pm, const RenderOptions& opt) {
  const uint64_t points = pm.mesh.point_count();
  memory::require("render", frame_estimate(pm, opt, true),
                  "a " + std::to_string(opt.camera.width) + " x " + std::to_string(opt.camera.height) +
                      " image, its pixel lists and " + std::to_string(points) + " projected points",
                  opt.max_memory);
}

// "FILE: render", or "render" for a mesh made in memory.
std::string render_of(const PreparedMesh& pm) {
  return pm.mesh.source.empty() || pm.mesh.source == "<memory>" ? "render" : pm.mesh.source + ": render";
}

// The Error for lists beyond the budget, naming the mesh and the memory.
Error lists_too_large(const PreparedMesh& pm, const RenderOptions& opt, const PixelListsTooLarge& e) {
  const uint64_t limit = memory::effective_limit(opt.max_memory);
  return Error(render_of(pm) + ": needs more than " +
               memory::format_bytes(frame_estimate(pm, opt, false) + e.entries * sizeof(PixelEntry)) + " (a " +
               std::to_string(opt.camera.width) + " x " + std::to_string(opt.camera.height) +
               " image whose pixel lists need room for more than " + std::to_string(e.max_entries) +
               " entries: the rays cross that many boundary faces, as where many cells overlap); the limit is " +
               memory::format_bytes(limit) +
               (opt.max_memory ? " (max memory)" : " (the memory this machine has available)"));
}

// The casts of one frame, after its Prep.II and visibility in `data`.
template <class T>
void cast_frame(FrameCast& cast, const ScreenLists<T>& data, const NearZone& zone,
                const simd::PacketKernels* kernels) {
  if constexpr (std::is_same_v<T, float>) {
    cast_packets(cast, data.screen, data.lists, *kernels, zone);
    if (zone.active()) {
      // The near zone's walk is in double precision: the scalar path's
      // screen points, made here for the packet path.
      ScreenPoints screen;
      transform_points(cast.mesh.mesh, cast.mesh.point_scalars(), cast.mesh.cell_scalars(), cast.frame, cast.range.lo,
                       cast.range.hi, screen);
      cast_near_zone_packets(cast, zone, screen, data.screen, data.lists, *kernels);
    }
  } else {
    const uint8_t* near = zone.pixel.empty() ? nullptr : zone.pixel.data();
    cast_scalar(cast, data.screen, data.lists, PixelSelection{near, 0});
    if (zone.active())
      cast_near_zone(cast, zone, data.screen, data.lists, data.screen.z_scale, PixelSelection{near, 1});
  }
}

RenderResult render_frame(const PreparedMesh& pm, const RenderOptions& opt, detail::FrameArrays* reuse) {
  auto t_total = Clock::now();
  ViewFrame frame = make_view_frame(opt.camera, pm.bounds);
  RenderResult result;
  RenderStats& st = result.stats;
  st.width = frame.width;
  st.height = frame.height;
  st.prep1_s = pm.prep1_seconds;
  Image& image = result.image;
  image.width = frame.width;
  image.height = frame.height;
  image.rgba.assign(size_t(frame.width) * frame.height * 4, 0.0f);
  const simd::PacketKernels* kernels = packet_kernels_for(opt.isa, pm);
  // The kernels have neither the additive blend nor isosurfaces of cell
  // data (none inside cells: only the scalar path's walk knows that).
  const bool surfaces = opt.blend == BlendMode::isosurface || !opt.iso_values.empty();
  if (opt.blend == BlendMode::additive || (surfaces && !pm.cell_scalars().empty())) kernels = nullptr;
  st.isa = kernels ? kernels->name : "scalar";
  st.lanes = kernels ? kernels->lanes : 1;
  DepthOut depth;
  if (opt.depth_opacity) depth.z.assign(size_t(frame.width) * frame.height, std::numeric_limits<double>::infinity());
  LostPixels lost;
  progress::Meter meter(&opt.progress, "frame");
  make_arena(opt.threads).execute([&] {
    // Prep.II (with the near zone and the rays' ends) and visibility
    // (timed inside), then ray casting.
    const auto t2 = Clock::now();
    const NearZone zone = build_near_zone(pm, frame);
    const RayEnds ends = ray_ends(frame, opt);
    FrameCast cast(pm, opt, frame, ends, image, st, depth, lost, meter, kernels != nullptr);  // (with shading's gradients)
    const double extra_prep2 = seconds_since(t2);
    auto run = [&](auto& data) {
      prepare_frame(pm, frame, cast.range, kernels, zone, data, entry_budget(pm, opt), &st);
      st.prep2_s += extra_prep2;
      meter.phase(0, 0.99, uint64_t(TileGrid(frame.width, frame.height).count()));
      const auto t = Clock::now();
      cast_frame(cast, data, zone, kernels);
      st.raycast_s = seconds_since(t);
      st.frame_bytes = data.bytes() + zone.bytes() + ends.bytes() + vector_bytes(depth.z) +
                       (cast.shading ? cast.shading->bytes() : 0);
    };
    // (Arrays kept from an earlier frame are resized, not refilled: every
    // value a frame reads is written by it first.)
    ScreenLists<float> packets;
    ScreenLists<double> scalar;
    if (kernels) run(reuse ? reuse->packets : packets);
    else run(reuse ? reuse->scalar : scalar);
  });
  if (opt.cancel && opt.cancel->load()) throw Error("render: cancelled");
  if (!lost.mask.empty()) fill_lost_pixels(image, lost.mask);
  if (opt.depth_opacity) result.depth = window_depths(frame, depth);
  st.total_s = seconds_since(t_total);
  meter.finish();
  return result;
}

RenderResult render_checked(const PreparedMesh& pm, const RenderOptions& opt, detail::FrameArrays* reuse) {
  check_options(opt);
  check_frame_memory(pm, opt);
  // Nothing of the prepared mesh changes during a render: whatever it could
  // not allocate, the mesh stays as it was for the next call.
  try {
    return render_frame(pm, opt, reuse);
  } catch (const PixelListsTooLarge& e) {
    throw lists_too_large(pm, opt, e);
  } catch (const std::bad_alloc&) {
    throw Error("render: out of memory for a " + std::to_string(opt.camera.width) + " x " +
                std::to_string(opt.camera.height) + " frame");
  } catch (const std::length_error&) {
    throw Error("render: a " + std::to_string(opt.camera.width) + " x " + std::to_string(opt.camera.height) +
                " frame is larger than an array can be");
  }
}

}  // namespace

uint64_t frame_bytes(const PreparedMesh& pm, const RenderOptions& opt) {
  check_options(opt);
  check_frame_memory(pm, opt);
  const ViewFrame frame = make_view_frame(opt.camera, pm.bounds);
  const simd::PacketKernels* kernels = packet_kernels_for(opt.isa, pm);
  uint64_t bytes = 0;
  // The frame's lists are built to be measured: the same limits as a render.
  try {
    make_arena(opt.threads).execute([&] {
      const NearZone zone = build_near_zone(pm, frame);
      auto measure = [&](auto& data) {
        prepare_frame(pm, frame, scalar_range(pm, opt), kernels, zone, data, entry_budget(pm, opt));
        bytes = data.bytes() + zone.bytes() + ray_ends(frame, opt).bytes();
      };
      if (kernels) {
        ScreenLists<float> data;
        measure(data);
      } else {
        ScreenLists<double> data;
        measure(data);
      }
    });
  } catch (const PixelListsTooLarge& e) {
    throw lists_too_large(pm, opt, e);
  } catch (const std::bad_alloc&) {
    throw Error(render_of(pm) + ": out of memory for the pixel lists of a " + std::to_string(opt.camera.width) +
                " x " + std::to_string(opt.camera.height) + " frame");
  }
  return bytes;
}

RenderResult render(const PreparedMesh& pm, const RenderOptions& opt) { return render_checked(pm, opt, nullptr); }

RenderResult render(const PreparedMesh& pm, const RenderOptions& opt, FrameBuffers& buffers) {
  const ArraysClaim claim(buffers.arrays_.get());
  return render_checked(pm, opt, claim.arrays);  // (in use elsewhere: null, the frame's own arrays)
}

}  // namespace tetcast
