#pragma once
// The JSON documents tetcast reports, written in one place for the command
// line and the Python module (docs/formats.md): the facts of a prepared
// mesh (`tetcast info`, Mesh.info()) and the statistics of a frame
// (--stats-json, Image.stats).
#include <string>
#include <vector>

#include "tetcast/render.hpp"

namespace tetcast {

// `tetcast info`: the mesh as read and as rendered, where it came from,
// the memory of the default view, and the warnings (the reader's, Prep.I's,
// then `extra_warnings`). The default view is measured under `max_memory`
// (RenderOptions::max_memory). Ends with a newline.
std::string mesh_info_json(const PreparedMesh& mesh, const std::vector<std::string>& extra_warnings = {},
                           uint64_t max_memory = 0);

// --stats-json of one frame, every line after the first prefixed by
// `indent` (for an array of frames). No trailing newline.
std::string render_stats_json(const RenderStats& stats, const MeshInfo& info, double unit_distance,
                              const std::string& indent = "");

}  // namespace tetcast
