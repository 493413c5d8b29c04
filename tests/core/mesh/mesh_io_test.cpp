#include "isocorr/mesh/mesh_io.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

#include "isocorr/mesh/procedural_shapes.h"

namespace isocorr {
namespace {

namespace fs = std::filesystem;

class MeshIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("isocorr_mesh_io_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  fs::path dir_;
};

TEST_F(MeshIo, RoundTripsEveryFormat) {
  const TriangleMesh sphere = icosphere(2);
  for (const char* ext : {".off", ".obj", ".ply", ".stl"}) {
    for (bool binary : {false, true}) {
      if (binary && (std::string(ext) == ".off" || std::string(ext) == ".obj")) continue;
      const fs::path p = dir_ / (std::string("sphere") + (binary ? "_bin" : "") + ext);
      ASSERT_TRUE(write_mesh(sphere, p, binary)) << p;
      auto back = read_mesh(p);
      ASSERT_TRUE(back) << p << ": " << back.error().message;
      EXPECT_EQ(back->n_faces(), sphere.n_faces()) << p;
      // STL stores corners per face; the reader welds them back into shared vertices.
      EXPECT_EQ(back->n_vertices(), sphere.n_vertices()) << p;
      if (std::string(ext) != ".stl") {
        for (std::size_t v = 0; v < sphere.n_vertices(); ++v) {
          for (int c = 0; c < 3; ++c) EXPECT_NEAR(back->positions[v][c], sphere.positions[v][c], 1e-6);
        }
      }
    }
  }
}

TEST_F(MeshIo, ReadsFromMemory) {
  const std::string off = "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n";
  auto m = read_mesh_from_memory(off, MeshFormat::kOff, "upload");
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->n_vertices(), 4u);
  EXPECT_EQ(m->n_faces(), 2u);
  EXPECT_EQ(m->triangles[1], (Triangle{1, 3, 2}));
}

TEST_F(MeshIo, OffFilesParsedAtOnceComeOutAsParsedAlone) {
  // OFF parses do not wait for each other (each takes a reader of its own): several threads
  // parsing different files, while other formats go through the shared readers, must each get
  // exactly what a parse on its own gives.
  const std::string texts[] = {mesh_to_off_text(icosphere(4)), mesh_to_off_text(torus(1.0, 0.3, 60, 20)),
                               mesh_to_off_text(make_creature({.subdivisions = 3}))};
  std::vector<TriangleMesh> alone;
  for (const std::string& t : texts) {
    auto m = read_mesh_from_memory(t, MeshFormat::kOff, "alone");
    ASSERT_TRUE(m) << m.error().message;
    alone.push_back(std::move(*m));
  }
  const fs::path ply = dir_ / "sphere.ply";
  ASSERT_TRUE(write_mesh(icosphere(2), ply, true));
  std::atomic<int> mismatches{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 6; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < 8; ++round) {
        if (t == 5) {  // a PLY reader alongside, through the shared ones
          if (!read_mesh(ply)) ++mismatches;
          continue;
        }
        const std::size_t k = static_cast<std::size_t>(t + round) % std::size(texts);
        auto m = read_mesh_from_memory(texts[k], MeshFormat::kOff, "concurrent");
        if (!m || m->positions != alone[k].positions || m->triangles != alone[k].triangles) ++mismatches;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(mismatches.load(), 0);
}

void expect_invalid(const Result<TriangleMesh>& r, const std::string& fragment) {
  ASSERT_FALSE(r) << "expected an error mentioning '" << fragment << "'";
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument) << r.error().message;
  EXPECT_NE(r.error().message.find(fragment), std::string::npos) << r.error().message;
}

TEST_F(MeshIo, BadFilesGiveClearErrors) {
  expect_invalid(read_mesh(write("quad.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n")),
                 "face 0 has 4 vertices");
  // The first face that is not a triangle is the one named, wherever it is.
  expect_invalid(read_mesh(write("late_quad.off",
                                 "OFF\n5 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 2 0\n3 0 1 2\n4 0 1 2 3\n5 0 1 2 3 4\n")),
                 "face 1 has 4 vertices");
  expect_invalid(read_mesh(write("nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n")),
                 "non-finite");
  expect_invalid(read_mesh(write("inf.obj", "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n")), "non-finite");
  expect_invalid(read_mesh(write("nofaces.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n")), "no faces");
  expect_invalid(read_mesh(write("empty.off", "")), "empty");
  expect_invalid(read_mesh(write("repeat.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 1\n")), "repeats vertex");
  expect_invalid(read_mesh(write("mesh.xyz", "1 2 3\n")), "unknown mesh format");
  const auto missing = read_mesh(dir_ / "does_not_exist.off");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
}

TEST_F(MeshIo, OutOfRangeIndexIsRejected) {
  const auto r = read_mesh(write("range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument) << r.error().message;
}

TEST_F(MeshIo, GarbageAndHostileHeadersDoNotCrash) {
  const std::string cases[] = {
      "OFF\n1000000000 1 0\n0 0 0\n",          // declares a billion vertices
      "OFF\n3 1000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
      "OFF\n3 1 0\n0 0\n",                       // truncated
      "\x01\x02\x03garbage\xff\xfe",
      "OFF\n-5 -5 0\n",
  };
  int k = 0;
  for (const auto& text : cases) {
    for (const char* ext : {".off", ".ply", ".obj", ".stl"}) {
      const auto r = read_mesh(write("bad" + std::to_string(k++) + ext, text));
      EXPECT_FALSE(r) << "case " << k << ext;
    }
  }
}

TEST_F(MeshIo, CheckMeshValidatesInMemoryMeshes) {
  TriangleMesh m = icosphere(1);
  EXPECT_TRUE(check_mesh(m));
  m.triangles[3][1] = 9999;
  EXPECT_FALSE(check_mesh(m));
  m = icosphere(1);
  m.positions[2][0] = std::nan("");
  EXPECT_FALSE(check_mesh(m));
}

}  // namespace
}  // namespace isocorr
