#pragma once
// `tetcast animate`: one frame per time step, the preparation kept while
// only the values change.
#include <functional>
#include <memory>
#include <string>

#include "tetcast/tetcast.hpp"

namespace tetcast::cli {

struct AnimateArgs {
  std::string time_steps = "all";  // all, A:B or A:B:S (B included)
  bool range_per_step = false;
  std::string output_dir;
  std::string stats_path;
};

// What main.cpp's options give the command.
struct AnimateContext {
  std::string path;
  LoadOptions load;
  ScalarSelection selection;
  RenderOptions options;  // camera, transfer function file, range (when given), threads
  bool range_given = false;
  // The defaults that depend on the mesh (camera, unit distance, automatic
  // transfer function over options.scalar_range).
  std::function<void(RenderOptions&, const std::shared_ptr<const PreparedMesh>&)> apply_defaults;
  std::function<std::string(const RenderStats&, const MeshInfo&, double unit_distance)> stats_json;
  std::function<void(const std::string& path, const std::string& text)> write_text;
};

// The steps `spec` selects among `count` (all, A:B or A:B:S, B included).
// Throws Error for a malformed or out-of-range spec.
std::vector<size_t> parse_time_steps(const std::string& spec, size_t count);

int run_animate(const AnimateContext& context, const AnimateArgs& args);

}  // namespace tetcast::cli
