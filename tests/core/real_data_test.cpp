// Checks on the benchmark meshes in ../shared/data (research licences: used in place, never
// copied). Skipped with a message when the data is not beside the checkout.
#include <gtest/gtest.h>

#include <filesystem>

#include "isocorr/correspondence.h"
#include "isocorr/evaluation.h"
#include "isocorr/mesh_io.h"

namespace isocorr {
namespace {

namespace fs = std::filesystem;

fs::path data_dir() {
  if (const char* env = std::getenv("ISOCORR_DATA")) return env;
  return ISOCORR_SHARED_DATA;
}

TEST(RealData, ScapePairIsMatchedAsWellAsThePaper) {
  const fs::path a = data_dir() / "scape/mesh000.off", b = data_dir() / "scape/mesh001.off";
  if (!fs::exists(a) || !fs::exists(b)) GTEST_SKIP() << "benchmark data not found at " << data_dir();
  auto s = read_mesh(a);
  auto t = read_mesh(b);
  ASSERT_TRUE(s && t);
  auto prepared = prepare_pair(*s, *t, 100, 0, nullptr, nullptr);
  ASSERT_TRUE(prepared) << prepared.error().message;
  GeodesicRows rows;
  auto r = match_prepared(prepared->first, prepared->second, {}, nullptr, nullptr, &rows);
  ASSERT_TRUE(r) << r.error().message;
  VertexPairs pairs;
  for (const Match& m : r->matches) {
    pairs.source.push_back(m.source_vertex);
    pairs.target.push_back(m.target_vertex);
  }
  const GroundTruth gt = identity_ground_truth(s->n_vertices());
  const MapEvaluation ev = evaluate_map(pairs, prepared->first.rows, prepared->first.diameter, rows,
                                        prepared->second.diameter, &gt);
  EXPECT_LT(ev.D_grd, 0.029);  // paper, Table 1, SCAPE GA+AS
  EXPECT_LT(ev.frac_err_above_0_1, 0.05);
  // The pinched non-manifold vertex of every SCAPE mesh must not stop anything.
  EXPECT_EQ(prepared->first.report.n_components, 1u);
}

}  // namespace
}  // namespace isocorr
