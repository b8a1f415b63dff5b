// `tetcast animate`: reads each time step's arrays, puts them on the mesh
// prepared once (with_scalars) and renders a frame; a step whose geometry
// differs from the prepared one (a moving mesh) is prepared again, and the
// command says so.
#include <nlohmann/json.hpp>

#include "cli/animate.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <sstream>

#include <unistd.h>

namespace tetcast::cli {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A progress bar on standard error, drawn only on a terminal.
class Progress {
 public:
  explicit Progress(size_t total) : total_(total), on_(::isatty(STDERR_FILENO) == 1) {}
  void show(size_t done, const std::string& note = {}) const {
    if (!on_) return;
    const int width = 30, filled = total_ ? int(width * done / total_) : width;
    std::fprintf(stderr, "\r[%s%s] %zu/%zu %s\x1b[K", std::string(size_t(filled), '#').c_str(),
                 std::string(size_t(width - filled), ' ').c_str(), done, total_, note.c_str());
    std::fflush(stderr);
  }
  // Prints a line above the bar.
  void say(const std::string& line) const {
    if (on_) std::fprintf(stderr, "\r\x1b[K");
    std::cerr << "tetcast: " << line << "\n";
  }
  void finish() const {
    if (on_) std::fprintf(stderr, "\n");
  }

 private:
  size_t total_;
  bool on_;
};

size_t parse_index(const std::string& text, const std::string& spec) {
  size_t v = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size())
    throw Error("--time-steps: '" + spec + "' is not all, A:B or A:B:S with whole numbers");
  return v;
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// (quoting and escaping by the JSON library)
std::string json_string(const std::string& s) {
  return nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);  // (bytes that are not UTF-8: U+FFFD)
}

// The rendered values' range of one step's arrays.
std::pair<double, double> value_range(const CellMesh& step, const ScalarSelection& selection) {
  const SelectedScalar s = select_scalar(step, selection.name);
  if (s.values.empty()) return {0, 0};
  const auto [lo, hi] = std::minmax_element(s.values.begin(), s.values.end());
  return {*lo, *hi};
}

}  // namespace

std::vector<size_t> parse_time_steps(const std::string& spec, size_t count) {
  std::vector<size_t> out;
  if (spec == "all") {
    for (size_t k = 0; k < count; ++k) out.push_back(k);
    return out;
  }
  std::vector<std::string> parts;
  std::stringstream in(spec);
  for (std::string p; std::getline(in, p, ':');) parts.push_back(p);
  if (parts.size() < 2 || parts.size() > 3 || spec.back() == ':')
    throw Error("--time-steps: '" + spec + "' is not all, A:B or A:B:S");
  const size_t a = parse_index(parts[0], spec), b = parse_index(parts[1], spec);
  const size_t s = parts.size() == 3 ? parse_index(parts[2], spec) : 1;
  if (s == 0) throw Error("--time-steps: the stride in '" + spec + "' must be positive");
  if (a > b) throw Error("--time-steps: '" + spec + "' starts after it ends");
  if (b >= count)
    throw Error("--time-steps: step " + std::to_string(b) + " is out of range: there are " + std::to_string(count) +
                " steps (0 to " + std::to_string(count - 1) + ")");
  for (size_t k = a; k <= b; k += s) out.push_back(k);
  return out;
}

int run_animate(const AnimateContext& c, const AnimateArgs& args) {
  const TimeSeries series = open_time_series(c.path, c.load);
  const std::vector<size_t> steps = parse_time_steps(args.time_steps, series.size());
  Progress progress(steps.size());
  progress.say(c.path + ": " + std::to_string(series.size()) + " time step" + (series.size() == 1 ? "" : "s") +
               " (" + series.kind + "), rendering " + std::to_string(steps.size()));

  LoadOptions arrays_only = c.load;
  arrays_only.arrays_only = true;
  // One scalar range for every frame unless told otherwise: a first pass
  // over the steps' arrays.
  std::optional<std::pair<double, double>> fixed = c.options.scalar_range;
  if (!fixed && !args.range_per_step) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (size_t k = 0; k < steps.size(); ++k) {
      progress.show(k, "scanning the range");
      const auto [a, b] = value_range(read_time_step(series, steps[k], arrays_only), c.selection);
      lo = std::min(lo, a), hi = std::max(hi, b);
    }
    fixed = std::pair{lo, hi};
  }

  std::shared_ptr<const PreparedMesh> prepared, shown;
  uint64_t fingerprint = 0;
  RenderOptions options = c.options;
  std::string json = "[\n";
  for (size_t k = 0; k < steps.size(); ++k) {
    const size_t step = steps[k];
    progress.show(k, "step " + std::to_string(step));
    auto t = Clock::now();
    // The first step is read whole: its geometry is prepared.
    CellMesh cells = read_time_step(series, step, prepared ? arrays_only : c.load);
    const double read_s = seconds_since(t);
    t = Clock::now();
    bool prepare_again = !prepared;
    std::string why;
    if (prepared && cells.point_count() > 0 && geometry_fingerprint(cells) != fingerprint) {
      prepare_again = true;
      why = "its points or cells differ from the prepared ones (a moving mesh)";
    }
    if (prepared && !prepare_again) {
      why = scalars_need_prepare(*prepared, cells, c.selection);
      prepare_again = !why.empty();
      if (prepare_again && cells.point_count() == 0) {  // the reader gave arrays only: read it whole
        cells = read_time_step(series, step, c.load);
      }
    }
    if (prepare_again) {
      if (prepared) progress.say("step " + std::to_string(step) + ": prepared again: " + why);
      fingerprint = geometry_fingerprint(cells);
      for (const std::string& w : cells.warnings) progress.say("warning: " + w);
      prepared = prepare(TetMesh::from_cells(std::move(cells), c.selection), options.threads);
      shown = prepared;
    } else {
      // (Checked above: the values alone, not scalars_need_prepare again.)
      const SelectedScalar pick = select_scalar(cells, c.selection.name);
      shown = with_scalars(prepared, pick.values, pick.cell ? ScalarAssociation::cell : ScalarAssociation::point,
                           pick.name);
    }
    const double update_s = seconds_since(t);
    // The mesh's defaults (transfer function, unit distance) from the first
    // frame, over the fixed range; per step with --range-per-step.
    if (k == 0 || args.range_per_step) {
      options = c.options;
      if (!c.range_given) {
        const MeshInfo info = mesh_info(*shown);
        options.scalar_range = args.range_per_step ? std::pair{info.scalar_min, info.scalar_max} : *fixed;
      }
      c.apply_defaults(options, shown);
    }
    t = Clock::now();
    const RenderResult r = render(*shown, options);
    const double frame_s = seconds_since(t);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04zu.png", k);
    t = Clock::now();
    if (k == 0) std::filesystem::create_directories(args.output_dir);  // once a frame is there to write
    write_image(r.image, (std::filesystem::path(args.output_dir) / name).string());
    const double write_s = seconds_since(t);
    json += "  {\"step\": " + std::to_string(step) + ", \"time\": " + json_number(series.times[step]) +
            ", \"file\": " + json_string(series.files.empty() ? series.path : series.files[step]) +
            ", \"image\": " + json_string(name) + ", \"prepared_again\": " + (prepare_again ? "true" : "false") +
            ", \"read_s\": " + json_number(read_s) + ", \"update_s\": " + json_number(update_s) +
            ", \"frame_s\": " + json_number(frame_s) + ", \"write_s\": " + json_number(write_s) +
            ", \"scalar_range\": [" + json_number(options.scalar_range->first) + ", " +
            json_number(options.scalar_range->second) +
            "], \"stats\": " + c.stats_json(r.stats, mesh_info(*shown), options.unit_distance) + "}" +
            (k + 1 < steps.size() ? ",\n" : "\n");
  }
  json += "]\n";
  progress.show(steps.size());
  progress.finish();
  if (!args.stats_path.empty()) c.write_text(args.stats_path, json);
  std::cerr << "tetcast: wrote " << steps.size() << " frames to " << args.output_dir << "\n";
  return 0;
}

}  // namespace tetcast::cli
