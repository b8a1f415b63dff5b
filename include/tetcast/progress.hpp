#pragma once
// Progress of long work: reading a file, splitting its cells into tets,
// Prep.I and a frame report through one callback, given in LoadOptions,
// PrepareOptions and RenderOptions.
#include <functional>
#include <string_view>

namespace tetcast {

// Called with a stage's name and the fraction of it done, in [0, 1]. The
// stages: "read" (read_cells, load_mesh), "split" (the cells into tets:
// load_mesh, TetMesh::from_cells), "prepare" (Prep.I) and "frame" (render:
// tiles cast / tiles). Within one library call every stage it runs starts
// at 0, never goes back and ends at 1 when the stage completes; between,
// a call comes at most every hundredth of the stage (about 100 calls), so
// it may do a little work (draw a bar). The calls come from the thread that
// called the library (worker threads only count what they did), never two
// at once; a callback shared by calls running on several threads must
// guard itself. It may throw: the exception ends the work and leaves the
// library call (a render leaves its prepared mesh unchanged and usable).
using Progress = std::function<void(std::string_view stage, double fraction)>;

}  // namespace tetcast
