// The JSON of `tetcast info` and --stats-json (report_json.hpp), written
// by hand so that the layout stays as documented: one key a line, numbers
// as short as reads back exactly, null for what is not finite.
#include <nlohmann/json.hpp>

#include "tetcast/report.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <sys/resource.h>

#include "scene/prepared_mesh.hpp"
#include "tetcast/cells.hpp"

namespace tetcast {
namespace {

// The shortest text that reads back to the same double (Python's
// Mesh.info() and Image.stats are parsed from it: nothing may be rounded).
std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  const auto end = std::to_chars(buf, buf + sizeof buf, v).ptr;
  return std::string(buf, end);
}

// (quoting and escaping by the JSON library)
std::string json_string(const std::string& s) {
  return nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);  // (bytes that are not UTF-8: U+FFFD)
}

uint64_t peak_rss_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return uint64_t(usage.ru_maxrss) * 1024;
}

std::string json_numbers(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + json_number(v[k]);
  return s + "]";
}

const char* cell_data_name(CellDataMode m) { return m == CellDataMode::average ? "average" : "exact"; }

// What the file held and what the tetrahedralisation made of it.
std::string origin_json(const PreparedMesh& pm, const std::vector<std::string>& warnings) {
  const std::string& scalar_name = pm.mesh.scalar_name;
  const MeshOrigin& g = pm.mesh.origin;
  std::ostringstream o;
  o << "  \"format\": " << json_string(g.format) << ",\n"
    << "  \"cells\": " << g.cells << ",\n"
    << "  \"cell_types\": [";
  for (size_t k = 0; k < g.cell_types.size(); ++k) {
    const char* name = cell_type_name(g.cell_types[k].first);
    o << (k ? ", " : "") << "{\"type\": " << g.cell_types[k].first << ", \"name\": "
      << json_string(name ? name : "unknown") << ", \"count\": " << g.cell_types[k].second << "}";
  }
  o << "],\n"
    << "  \"skipped_cells\": " << g.skipped_cells << ",\n"
    << "  \"higher_order_cells\": " << g.higher_order_cells << ",\n"
    << "  \"higher_order_rendering\": \"by their corner points\",\n"
    << "  \"added_points\": " << g.added_points << ",\n"
    << "  \"dropped_collapsed_tets\": " << g.dropped_tets << ",\n"
    << "  \"arrays\": [";
  for (size_t k = 0; k < g.arrays.size(); ++k) {
    const ArraySummary& a = g.arrays[k];
    o << (k ? "," : "") << "\n    {\"name\": " << json_string(a.name) << ", \"association\": \""
      << (a.cell ? "cell" : "point") << "\", \"components\": " << a.components << ", \"range\": ["
      << json_number(a.lo) << ", " << json_number(a.hi) << "]}";
  }
  o << (g.arrays.empty() ? "" : "\n  ") << "],\n"
    << "  \"time_steps\": {\"count\": " << g.times.size() << ", \"values\": " << json_numbers(g.times)
    << ", \"read\": " << (g.time_step >= 0 ? std::to_string(g.time_step) : "null") << "},\n";
  const bool has_scalar = !scalar_name.empty();
  o << "  \"scalar\": {\"name\": " << (has_scalar ? json_string(scalar_name) : "null")
    << ", \"component\": " << (g.scalar_component.empty() ? "null" : json_string(g.scalar_component))
    << ", \"association\": " << (!has_scalar ? "null" : g.cell_scalar ? "\"cell\"" : "\"point\"")
    << ", \"cell_data\": "
    << (has_scalar && g.cell_scalar ? std::string("\"") + cell_data_name(g.cell_data) + "\"" : "null") << "},\n"
    << "  \"mean_cell_size\": " << json_number(g.mean_cell_size) << ",\n"
    << "  \"default_unit_distance\": " << json_number(mesh_unit_distance(pm)) << ",\n"
    << "  \"warnings\": [";
  for (size_t k = 0; k < warnings.size(); ++k) o << (k ? ", " : "") << json_string(warnings[k]);
  o << "],\n";
  return o.str();
}

std::string info_json(const MeshInfo& i, uint64_t default_frame_bytes, const std::string& origin) {
  std::ostringstream o;
  auto arr = [](const double* v) {
    std::string s = "[";  // (appended, not "[" + ...: GCC 12 warns falsely of overlapping copies)
    s += json_number(v[0]) + ", " + json_number(v[1]) + ", " + json_number(v[2]);
    return s + "]";
  };
  o << "{\n"
    << "  \"points\": " << i.points << ",\n"
    << "  \"tets\": " << i.tets << ",\n"
    << "  \"triangles\": " << i.triangles << ",\n"
    << "  \"boundary_triangles\": " << i.boundary_triangles << ",\n"
    << "  \"render_tets\": " << i.render_tets << ",\n"
    << "  \"render_boundary_triangles\": " << i.render_boundary_triangles << ",\n"
    << "  \"components\": " << i.components << ",\n"
    << "  \"dropped_degenerate_tets\": " << i.dropped_degenerate << ",\n"
    << "  \"dropped_no_value_tets\": " << i.dropped_no_value << ",\n"
    << "  \"folded_faces\": " << i.folded_faces << ",\n"
    << "  \"reoriented_tets\": " << i.reoriented << ",\n"
    << "  \"bbox\": {\"min\": " << arr(i.bounds.lo) << ", \"max\": " << arr(i.bounds.hi) << "},\n"
    << "  \"scalar_range\": [" << json_number(i.scalar_min) << ", " << json_number(i.scalar_max) << "],\n"
    << "  \"memory_bytes\": " << i.memory_bytes << ",\n"
    << "  \"bytes_per_tet\": " << json_number(i.render_tets ? double(i.memory_bytes) / i.render_tets : 0) << ",\n"
    << "  \"default_view_frame_bytes\": " << default_frame_bytes << ",\n"
    << "  \"render_bytes_per_tet\": "
    << json_number(i.render_tets ? double(i.memory_bytes + default_frame_bytes) / i.render_tets : 0) << ",\n"
    << origin.substr(0, origin.size() - 2) << "\n"
    << "}\n";
  return o.str();
}

}  // namespace

std::string render_stats_json(const RenderStats& s, const MeshInfo& info, double unit_distance,
                              const std::string& indent) {
  std::ostringstream o;
  uint64_t bytes = info.memory_bytes + s.frame_bytes;
  o << indent << "{\n"
    << indent << "  \"width\": " << s.width << ",\n"
    << indent << "  \"height\": " << s.height << ",\n"
    << indent << "  \"active_pixels\": " << s.active_pixels << ",\n"
    << indent << "  \"samples\": " << s.samples << ",\n"
    << indent << "  \"degenerate_pixels\": " << s.degenerate_pixels << ",\n"
    << indent << "  \"fallback_pixels\": " << s.fallback_pixels << ",\n"
    << indent << "  \"lost_pixels\": " << s.lost_pixels << ",\n"
    << indent << "  \"redone_pixels\": " << s.redone_pixels << ",\n"
    << indent << "  \"near_zone_pixels\": " << s.near_zone_pixels << ",\n"
    << indent << "  \"overlapping_pixels\": " << s.overlapping_pixels << ",\n"
    << indent << "  \"isa\": \"" << s.isa << "\",\n"
    << indent << "  \"lanes\": " << s.lanes << ",\n"
    << indent << "  \"lane_use\": " << json_number(s.lane_use) << ",\n"
    << indent << "  \"unit_distance\": " << json_number(unit_distance) << ",\n"
    << indent << "  \"prep1_s\": " << json_number(s.prep1_s) << ",\n"
    << indent << "  \"prep2_s\": " << json_number(s.prep2_s) << ",\n"
    << indent << "  \"visibility_s\": " << json_number(s.visibility_s) << ",\n"
    << indent << "  \"raycast_s\": " << json_number(s.raycast_s) << ",\n"
    << indent << "  \"total_s\": " << json_number(s.total_s) << ",\n"
    << indent << "  \"render_bytes\": " << bytes << ",\n"
    << indent << "  \"bytes_per_tet\": " << json_number(info.render_tets ? double(bytes) / info.render_tets : 0) << ",\n"
    << indent << "  \"peak_rss_bytes\": " << peak_rss_bytes() << "\n"
    << indent << "}";
  return o.str();
}

std::string mesh_info_json(const PreparedMesh& pm, const std::vector<std::string>& extra_warnings,
                           uint64_t max_memory) {
  const MeshInfo info = mesh_info(pm);
  std::vector<std::string> warnings = pm.mesh.origin.warnings;
  warnings.insert(warnings.end(), info.warnings.begin(), info.warnings.end());
  warnings.insert(warnings.end(), extra_warnings.begin(), extra_warnings.end());
  // Memory at render time for the default view and size (512^2).
  RenderOptions default_view;
  default_view.max_memory = max_memory;
  return info_json(info, frame_bytes(pm, default_view), origin_json(pm, warnings));
}

}  // namespace tetcast
