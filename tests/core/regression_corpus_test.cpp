// Every file of tests/regressions/meshes is refused with a clear error, never a crash or hang.
#include <gtest/gtest.h>

#include <filesystem>

#include "isocorr/mesh/mesh_io.h"

namespace isocorr {
namespace {

namespace fs = std::filesystem;

TEST(RegressionCorpus, EveryBrokenMeshIsRefusedWithAMessage) {
  const fs::path dir = ISOCORR_REGRESSIONS "/meshes";
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    ++files;
    const auto r = read_mesh(entry.path());
    ASSERT_FALSE(r) << entry.path() << " was accepted";
    EXPECT_TRUE(r.error().code == ErrorCode::kInvalidArgument || r.error().code == ErrorCode::kResourceExhausted)
        << entry.path() << ": " << error_code_name(r.error().code);
    EXPECT_NE(r.error().message.find(entry.path().filename().string()), std::string::npos)
        << "the message names the file: " << r.error().message;
    EXPECT_GT(r.error().message.size(), entry.path().string().size() + 5) << "and the problem: " << r.error().message;
  }
  EXPECT_GE(files, 30u);
}

}  // namespace
}  // namespace isocorr
