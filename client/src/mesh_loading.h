// Loading both meshes of a command, timed, with errors that say which side failed.
#pragma once

#include <string>
#include <utility>

#include "isocorr/mesh/mesh.h"
#include "isocorr/util/status.h"

namespace isocorr::cli {

struct LoadedPair {
  TriangleMesh source, target;
  double seconds = 0;
};

// Reads SOURCE and TARGET (in parallel). Errors name the file.
Result<LoadedPair> load_pair(const std::string& source_path, const std::string& target_path);

}  // namespace isocorr::cli
