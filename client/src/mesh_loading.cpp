#include "mesh_loading.h"

#include <chrono>
#include <future>

#include "isocorr/mesh/mesh_io.h"

namespace isocorr::cli {

Result<LoadedPair> load_pair(const std::string& source_path, const std::string& target_path) {
  const auto t0 = std::chrono::steady_clock::now();
  auto target_future = std::async(std::launch::async, [&] { return read_mesh(target_path); });
  auto source = read_mesh(source_path);
  auto target = target_future.get();
  if (!source) return source.error();
  if (!target) return target.error();
  LoadedPair out{std::move(*source), std::move(*target), 0};
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace isocorr::cli
