#pragma once
// ParaView's data collections (.pvd): the steps they list.
#include <string>
#include <vector>

namespace tetcast::io {

struct PvdStep {
  double time = 0;
  std::vector<std::string> files;  // its parts, as paths beside the .pvd
};

// The collection's DataSets grouped by timestep, ascending (a DataSet
// without one is step 0). Throws Error naming the file for XML that is not
// a collection, or a DataSet without a file.
std::vector<PvdStep> read_pvd_collection(const std::string& path);

}  // namespace tetcast::io
