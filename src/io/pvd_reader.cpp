// ParaView's data collections (.pvd): an XML list of DataSets, each with
// a time step, a part number and a file. One step is read as its files
// (through the registry's readers), their parts joined.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>

#include <pugixml.hpp>

#include "io/pvd_collection.hpp"
#include "io/reader_registry.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"

namespace tetcast::io {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw Error(path + ": " + what); }

double parse_time(const std::string& path, const char* text) {
  std::string_view s(text);
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  if (s.empty()) return 0;
  double v = 0;
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v))
    fail(path, "timestep \"" + std::string(text) + "\" of a DataSet is not a number");
  return v;
}

CellMesh read_pvd(const std::string& path, const LoadOptions& options, progress::Meter& meter) {
  const std::vector<PvdStep> steps = read_pvd_collection(path);
  if (options.time_step < -1 || options.time_step >= int64_t(steps.size()))
    fail(path, "time step " + std::to_string(options.time_step) + " is out of range: the collection has " +
                   std::to_string(steps.size()) + " (-1 = the last)");
  const size_t k = options.time_step < 0 ? steps.size() - 1 : size_t(options.time_step);
  LoadOptions inner = options;
  inner.time_step = -1;
  // The parts count as a whole on this read's meter: their own reads would
  // each start the stage again.
  inner.progress = nullptr;
  meter.phase(0, 1, steps[k].files.size());
  CellMesh mesh;
  for (size_t p = 0; p < steps[k].files.size(); ++p) {
    // A collection naming a collection (itself, say) would never end.
    if (&choose_reader(steps[k].files[p], inner) == &kPvdReader)
      fail(path, "DataSet file \"" + steps[k].files[p] + "\" is a collection itself: not read");
    CellMesh part = read_cells(steps[k].files[p], inner);
    if (p == 0) {
      mesh = std::move(part);
    } else {
      append_piece(mesh, std::move(part));
    }
    meter.add(1);
  }
  if (steps[k].files.size() > 1) weld_points(mesh);
  mesh.format = "ParaView data collection (.pvd) of " + (mesh.format.empty() ? std::string("files") : mesh.format);
  mesh.times.clear();
  for (const PvdStep& s : steps) mesh.times.push_back(s.time);
  mesh.time_step = int(k);
  return mesh;
}

Match match_pvd(const FileProbe& probe) {
  const bool ext = probe.extension == ".pvd";
  const std::string_view h = probe.head;
  const size_t root = h.find("<VTKFile");
  const bool content = root != std::string_view::npos && h.find("Collection", root) != std::string_view::npos &&
                       h.find("Collection", root) < h.find('>', root);
  if (content) return ext ? kContentAndExtensionMatch : kContentMatch;
  return ext ? kExtensionMatch : kNoMatch;
}

}  // namespace

std::vector<PvdStep> read_pvd_collection(const std::string& path) {
  const FileContents file(path);
  pugi::xml_document doc;
  const pugi::xml_parse_result parsed = doc.load_buffer(file.bytes().data(), file.bytes().size());
  if (!parsed) fail(path, std::string("not valid XML: ") + parsed.description() + " at byte " + std::to_string(parsed.offset));
  const pugi::xml_node root = doc.child("VTKFile");
  if (!root || std::string_view(root.attribute("type").value()) != "Collection")
    fail(path, "not a ParaView data collection (the root is not <VTKFile type=\"Collection\">)");
  const pugi::xml_node collection = root.child("Collection");
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::map<double, PvdStep> by_time;
  size_t index = 0;
  for (const pugi::xml_node d : collection.children("DataSet")) {
    ++index;
    const std::string name = d.attribute("file").value();
    if (name.empty()) fail(path, "DataSet " + std::to_string(index) + " names no file");
    const double t = parse_time(path, d.attribute("timestep").value());
    PvdStep& step = by_time[t];
    step.time = t;
    const std::filesystem::path f(name);
    step.files.push_back(f.is_absolute() ? f.string() : (folder / f).string());
  }
  if (by_time.empty()) fail(path, "the collection lists no DataSet");
  std::vector<PvdStep> out;
  for (auto& [t, s] : by_time) out.push_back(std::move(s));
  return out;
}

const ReaderEntry kPvdReader = {"ParaView data collection (.pvd)", &match_pvd, &read_pvd};

}  // namespace tetcast::io
