// The heat method's inner loops built for AVX give the baseline build's results bit for bit
// (heat_passes.h), on random factors and faces with every feature the passes handle: supernodes
// of several columns, column lists, partial entry ranges, vanishing gradients, corners that do
// not receive.
#include "heat_passes.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

namespace isocorr::heat_passes {
namespace {

struct RandomFactor {
  std::vector<std::int32_t> start, first, pattern_start, pattern, super_of;
  std::vector<float> value;
  Columns columns() const {
    return {start.data(), value.data(), first.data(), pattern_start.data(), pattern.data(), super_of.data()};
  }
};

// Supernodes of 1 to 3 columns, each with a random ascending pattern below it.
RandomFactor random_factor(std::size_t n, std::mt19937& rng) {
  RandomFactor f;
  f.start.push_back(0);
  f.pattern_start.push_back(0);
  std::size_t j = 0;
  while (j < n) {
    const std::size_t width = std::min<std::size_t>(n - j, 1 + rng() % 3);
    const auto s = static_cast<std::int32_t>(f.first.size());
    f.first.push_back(static_cast<std::int32_t>(j));
    for (std::size_t r = j + width; r < n; ++r) {
      if (rng() % 4 == 0) f.pattern.push_back(static_cast<std::int32_t>(r));
    }
    const std::size_t rows_below = f.pattern.size() - static_cast<std::size_t>(f.pattern_start.back());
    f.pattern_start.push_back(static_cast<std::int32_t>(f.pattern.size()));
    for (std::size_t c = j; c < j + width; ++c) {
      f.super_of.push_back(s);
      f.start.push_back(f.start.back() + static_cast<std::int32_t>(j + width - 1 - c + rows_below));
    }
    j += width;
  }
  f.first.push_back(static_cast<std::int32_t>(n));
  std::uniform_real_distribution<float> value(-0.5f, 0.5f);
  f.value.resize(static_cast<std::size_t>(f.start.back()));
  for (float& v : f.value) v = value(rng);
  return f;
}

std::vector<double> random_x(std::size_t size, std::mt19937& rng) {
  std::uniform_real_distribution<double> value(-1.0, 1.0);
  std::vector<double> x(size);
  for (double& v : x) v = value(rng);
  return x;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

template <int K>
void expect_same_passes() {
  if (!__builtin_cpu_supports("avx")) GTEST_SKIP() << "this processor has no AVX: only the baseline passes run here";
  std::mt19937 rng(K);
  constexpr std::size_t n = 300;
  const RandomFactor f = random_factor(n, rng);
  const Columns l = f.columns();
  std::vector<std::int32_t> some, lo(n), hi(n);
  for (std::size_t j = 0; j < n; ++j) {
    if (rng() % 3 == 0) some.push_back(static_cast<std::int32_t>(j));
    const std::int32_t count = f.start[j + 1] - f.start[j];
    lo[j] = count > 0 ? static_cast<std::int32_t>(rng() % static_cast<unsigned>(count + 1)) : 0;
    hi[j] = lo[j] + (count > lo[j] ? static_cast<std::int32_t>(rng() % static_cast<unsigned>(count - lo[j] + 1)) : 0);
  }
  const auto x0 = random_x(n * K, rng);
  auto a = x0, b = x0;
  baseline::forward<K>(l, a.data(), nullptr, n, nullptr, nullptr);
  avx::forward<K>(l, b.data(), nullptr, n, nullptr, nullptr);
  EXPECT_TRUE(same_bits(a, b)) << "forward, every column";
  EXPECT_FALSE(same_bits(a, x0)) << "the pass changed nothing: the test factor is empty";
  baseline::forward<K>(l, a.data(), some.data(), some.size(), lo.data(), hi.data());
  avx::forward<K>(l, b.data(), some.data(), some.size(), lo.data(), hi.data());
  EXPECT_TRUE(same_bits(a, b)) << "forward, a column list and entry ranges";
  baseline::backward<K>(l, a.data(), nullptr, n);
  avx::backward<K>(l, b.data(), nullptr, n);
  EXPECT_TRUE(same_bits(a, b)) << "backward, every column";
  baseline::backward<K>(l, a.data(), some.data(), some.size());
  avx::backward<K>(l, b.data(), some.data(), some.size());
  EXPECT_TRUE(same_bits(a, b)) << "backward, a column list";

  constexpr std::size_t n_faces = 500;
  std::vector<std::uint32_t> corners(3 * n_faces);
  for (auto& c : corners) c = static_cast<std::uint32_t>(rng() % n);
  std::uniform_real_distribution<float> value(-1.0f, 1.0f);
  std::vector<float> gradient(9 * n_faces), divergence(9 * n_faces);
  for (float& v : gradient) v = value(rng);
  for (float& v : divergence) v = value(rng);
  for (std::size_t f0 = 0; f0 < n_faces; f0 += 7) {  // faces whose gradient vanishes
    for (int c = 0; c < 9; ++c) gradient[9 * f0 + static_cast<std::size_t>(c)] = 0.0f;
  }
  std::vector<std::uint8_t> side(n);
  for (auto& s : side) s = static_cast<std::uint8_t>(rng() % 3);
  std::vector<std::uint32_t> face_ids;
  for (std::uint32_t f0 = 0; f0 < n_faces; f0 += 2) face_ids.push_back(f0);
  const Faces faces{corners.data(), gradient.data(), divergence.data()};
  const auto u = random_x(n * K, rng);
  std::vector<double> da(n * K, 0.0), db(n * K, 0.0);
  baseline::divergence<K>(faces, u.data(), da.data(), nullptr, n_faces, nullptr, 0);
  avx::divergence<K>(faces, u.data(), db.data(), nullptr, n_faces, nullptr, 0);
  EXPECT_TRUE(same_bits(da, db)) << "divergence, every face";
  baseline::divergence<K>(faces, u.data(), da.data(), face_ids.data(), face_ids.size(), side.data(), 1);
  avx::divergence<K>(faces, u.data(), db.data(), face_ids.data(), face_ids.size(), side.data(), 1);
  EXPECT_TRUE(same_bits(da, db)) << "divergence, a face list and one side";
}

TEST(HeatPasses, AvxGivesTheBaselineBitsForOneRightHandSide) { expect_same_passes<1>(); }
TEST(HeatPasses, AvxGivesTheBaselineBitsForTwoRightHandSides) { expect_same_passes<2>(); }
TEST(HeatPasses, AvxGivesTheBaselineBitsForFourRightHandSides) { expect_same_passes<4>(); }
TEST(HeatPasses, AvxGivesTheBaselineBitsForEightRightHandSides) { expect_same_passes<8>(); }

}  // namespace
}  // namespace isocorr::heat_passes
