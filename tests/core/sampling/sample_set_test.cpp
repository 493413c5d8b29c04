#include "isocorr/sampling/sample_set.h"

#include <gtest/gtest.h>

#include <limits>

namespace isocorr {
namespace {

std::vector<double> triangle_matrix() { return {0, 3, 4, 3, 0, 5, 4, 5, 0}; }

TEST(SampleSet, FromMatrixNormalises) {
  auto s = SampleSet::from_matrix({10, 20, 30}, triangle_matrix(), 0.0, 100);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_DOUBLE_EQ(s->diameter(), 5.0);
  EXPECT_FLOAT_EQ(s->distance(0, 2), 0.8f);
  EXPECT_FLOAT_EQ(s->distance(2, 1), 1.0f);
  auto t = SampleSet::from_matrix({10, 20, 30}, triangle_matrix(), 10.0);
  ASSERT_TRUE(t);
  EXPECT_FLOAT_EQ(t->distance(0, 1), 0.3f);
}

void expect_rejected(std::vector<std::uint32_t> ids, std::vector<double> d, double diameter,
                     const std::string& fragment, std::size_t n_vertices = 0) {
  auto s = SampleSet::from_matrix(std::move(ids), d, diameter, n_vertices);
  ASSERT_FALSE(s) << fragment;
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(s.error().message.find(fragment), std::string::npos) << s.error().message;
}

TEST(SampleSet, BadMatricesAreRejected) {
  auto d = triangle_matrix();
  expect_rejected({1, 2, 3}, {0, 1, 1, 0}, 0, "entries");
  expect_rejected({1, 2}, {0, 1, 1, 0}, 0, "at least 3");
  expect_rejected({1, 1, 3}, d, 0, "sampled twice");
  expect_rejected({1, 2, 300}, d, 0, "mesh has 100", 100);
  auto asym = d;
  asym[1] = 3.5;
  expect_rejected({1, 2, 3}, asym, 0, "not symmetric");
  auto neg = d;
  neg[1] = neg[3] = -3;
  expect_rejected({1, 2, 3}, neg, 0, "negative");
  auto nan = d;
  nan[5] = nan[7] = std::numeric_limits<double>::quiet_NaN();
  expect_rejected({1, 2, 3}, nan, 0, "not finite");
  auto diag = d;
  diag[4] = 1;
  expect_rejected({1, 2, 3}, diag, 0, "diagonal");
  expect_rejected({1, 2, 3}, d, 2.0, "smaller than the largest");
}

}  // namespace
}  // namespace isocorr
