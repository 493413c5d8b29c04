// Preparing a shape: N evenly spread samples with full rows, the reference diameter, the mesh
// report, and, for landmarks of large meshes, a coarse copy whose ids map to the mesh's own.
#include "isocorr/sampling/shape_preparation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "isocorr/mesh/procedural_shapes.h"

namespace isocorr {
namespace {

TEST(ShapePreparation, SamplesRowsAndDiameterAgree) {
  auto s = prepare_shape(make_creature({.subdivisions = 3}), 30);
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_EQ(s->samples.size(), 30u);
  ASSERT_EQ(s->rows.n_rows(), 30u);
  EXPECT_EQ(s->rows.n_vertices(), s->mesh.n_vertices());
  EXPECT_GT(s->diameter, 0);
  std::set<std::uint32_t> vertices;
  float largest = 0;
  for (std::size_t i = 0; i < 30; ++i) {
    vertices.insert(s->samples.vertex(i));
    EXPECT_EQ(s->rows.source(i), s->samples.vertex(i));
    EXPECT_FLOAT_EQ(s->rows.row(i)[s->samples.vertex(i)], 0.0f);
    for (std::size_t j = 0; j < 30; ++j) {
      // The sample matrix is the rows at the samples, normalised by the diameter.
      EXPECT_NEAR(s->samples.distance(i, j), s->rows.row(i)[s->samples.vertex(j)] / s->diameter, 1e-5);
    }
    const auto row = s->rows.row(i);
    largest = std::max(largest, *std::max_element(row.begin(), row.end()));
  }
  EXPECT_EQ(vertices.size(), 30u) << "distinct samples";
  EXPECT_LE(largest, s->diameter * (1 + 1e-6)) << "no distance exceeds the reference diameter";
  EXPECT_EQ(s->report.n_vertices, s->mesh.n_vertices());
  EXPECT_EQ(s->vertex_areas.size(), s->mesh.n_vertices());
  EXPECT_TRUE(s->original_vertex.empty());
  EXPECT_EQ(s->refinement, nullptr) << "only kHybrid adds heat-method distances";
}

TEST(ShapePreparation, TooFewVerticesIsRefusedNamingTheCount) {
  TriangleMesh tiny;
  tiny.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  tiny.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  auto s = prepare_shape(tiny, 10);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(s.error().message.find('4'), std::string::npos) << s.error().message;
}

TEST(ShapePreparation, HybridAddsHeatRowsAtTheSameSamples) {
  // A round sphere has no slivers and no sharp joints: the heat method is trusted there.
  auto s = prepare_shape(icosphere(3), 20, nullptr, GeodesicMethod::kHybrid);
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_NE(s->refinement, nullptr) << (s->report.warnings.empty() ? "" : s->report.warnings.back());
  ASSERT_EQ(s->refinement->samples.size(), 20u);
  for (std::size_t i = 0; i < 20; ++i) EXPECT_EQ(s->refinement->samples.vertex(i), s->samples.vertex(i));
}

TEST(ShapePreparation, LandmarksOfALargeMeshUseACoarseCopyWithTheMeshsIds) {
  const TriangleMesh big = make_creature({.subdivisions = 6});  // 40962 vertices at the base
  ASSERT_GT(big.n_vertices(), kLandmarkCoarseAbove);
  auto s = prepare_landmark_shape(big, 30);
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_EQ(s->original_vertex.size(), s->mesh.n_vertices());
  EXPECT_LT(s->mesh.n_vertices(), big.n_vertices());
  EXPECT_EQ(s->report.n_vertices, big.n_vertices()) << "the report is the original mesh's";
  for (const std::uint32_t v : s->original_vertex) ASSERT_LT(v, big.n_vertices());
  auto small = prepare_landmark_shape(make_creature({.subdivisions = 3}), 30);
  ASSERT_TRUE(small);
  EXPECT_TRUE(small->original_vertex.empty()) << "small meshes are used as they are";
}

}  // namespace
}  // namespace isocorr
