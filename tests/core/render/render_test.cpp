#include "isocorr/render/render.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <tuple>

#include "isocorr/mesh/edge_graph.h"
#include "isocorr/mesh/mesh_io.h"
#include "isocorr/mesh/procedural_shapes.h"

namespace isocorr {
namespace {

namespace fs = std::filesystem;

GeodesicRows rows_of(const TriangleMesh& m, const std::vector<std::uint32_t>& vertices) {
  const EdgeGraph g = EdgeGraph::build(m);
  GeodesicRows rows(m.n_vertices());
  DijkstraWorkspace work;
  for (std::uint32_t v : vertices) rows.compute(g, v, work);
  return rows;
}

TEST(Render, MatchColoursAreDistinct) {
  std::set<std::tuple<int, int, int>> seen;
  for (std::size_t i = 0; i < 100; ++i) {
    const Rgb c = match_colour(i);
    seen.insert({c.r, c.g, c.b});
  }
  EXPECT_EQ(seen.size(), 100u);
}

TEST(Render, BothShapesAppearWithTheMatchedColours) {
  const TriangleMesh a = make_creature({.subdivisions = 3});
  const TriangleMesh b = make_creature({.subdivisions = 3, .pose = 0.8});
  const std::vector<std::uint32_t> marked = {0, 100, 200, 300, 400, 500};
  std::vector<std::pair<std::uint32_t, std::uint32_t>> matches;
  for (std::uint32_t v : marked) matches.emplace_back(v, v);
  const auto ca = colour_by_matches(rows_of(a, marked), 0.3);
  const auto cb = colour_by_matches(rows_of(b, marked), 0.3);
  EXPECT_EQ(ca[marked[2]].r, match_colour(2).r);
  const Image image = render_pair(a, ca, b, cb, matches, {.width = 400, .height = 200});
  ASSERT_EQ(image.pixels.size(), 400u * 200u);
  std::size_t left = 0, right = 0, coloured_left = 0, coloured_right = 0;
  const Rgb target = match_colour(0);
  for (std::size_t y = 0; y < 200; ++y) {
    for (std::size_t x = 0; x < 400; ++x) {
      const Rgb& p = image.at(x, y);
      const bool background = p.r == 255 && p.g == 255 && p.b == 255;
      (x < 200 ? left : right) += background ? 0 : 1;
      // Shaded versions of match 0's colour keep its hue order.
      const bool like = !background && (target.r > target.b) == (p.r > p.b) && (target.g > target.b) == (p.g > p.b) &&
                        std::abs(int(p.r) - int(p.g)) > 40;
      (x < 200 ? coloured_left : coloured_right) += like ? 1 : 0;
    }
  }
  EXPECT_GT(left, 2000u);
  EXPECT_GT(right, 2000u);
  EXPECT_GT(coloured_left, 0u);
  EXPECT_GT(coloured_right, 0u);
}

TEST(Render, PngAndColouredPlyAreWritten) {
  const fs::path dir = fs::temp_directory_path() / ("isocorr_render_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  Image image(8, 4, {10, 20, 30});
  ASSERT_TRUE(write_png(image, dir / "x.png"));
  std::ifstream in(dir / "x.png", std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
  EXPECT_FALSE(write_png(Image{}, dir / "empty.png"));
  EXPECT_FALSE(write_png(image, dir / "no_such_dir" / "x.png"));

  const TriangleMesh m = icosphere(1);
  std::vector<Rgb> colours(m.n_vertices(), {200, 10, 10});
  ASSERT_TRUE(write_coloured_ply(m, colours, dir / "c.ply"));
  auto back = read_mesh(dir / "c.ply");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->n_vertices(), m.n_vertices());
  EXPECT_FALSE(write_coloured_ply(m, std::vector<Rgb>(3), dir / "bad.ply"));
  EXPECT_FALSE(write_coloured_ply(m, colours, dir / "c.off"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace isocorr
