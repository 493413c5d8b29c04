#include "isocorr/mesh/ply_binary.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <string>

#include "isocorr/mesh/mesh_io.h"

namespace isocorr {
namespace {

template <typename T>
void put(std::string& s, T v) {
  char b[sizeof v];
  std::memcpy(b, &v, sizeof v);
  s.append(b, sizeof v);
}

// Two triangles with a scanner's extra properties: a confidence per vertex (before z) and a
// flag per face after its list.
std::string scanner_ply() {
  std::string s =
      "ply\nformat binary_little_endian 1.0\ncomment scanner\nelement vertex 4\nproperty float x\n"
      "property float y\nproperty float confidence\nproperty float z\nelement face 2\n"
      "property list uchar int vertex_indices\nproperty uchar flags\nend_header\n";
  const float v[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0.5f}};
  for (const auto& p : v) {
    put(s, p[0]);
    put(s, p[1]);
    put(s, 0.25f);
    put(s, p[2]);
  }
  for (const auto& tri : {std::array<std::int32_t, 3>{0, 1, 2}, std::array<std::int32_t, 3>{1, 3, 2}}) {
    put(s, std::uint8_t{3});
    for (std::int32_t id : tri) put(s, id);
    put(s, std::uint8_t{7});
  }
  return s;
}

TEST(PlyBinary, ReadsTheScannerLayoutWithExtraProperties) {
  const std::string bytes = scanner_ply();
  auto soup = read_binary_ply(bytes, "scan.ply");
  ASSERT_TRUE(soup.has_value());
  ASSERT_TRUE(*soup) << soup->error().message;
  const PolygonSoup& s = **soup;
  ASSERT_EQ(s.positions.size(), 4u);
  EXPECT_EQ(s.positions[3], (Vec3{1, 1, 0.5}));
  ASSERT_EQ(s.faces.size(), 2u);
  EXPECT_EQ(s.faces[1], (Triangle{1, 3, 2}));
  EXPECT_FALSE(s.first_non_triangle);
  // And through read_mesh_from_memory, the same mesh.
  auto mesh = read_mesh_from_memory(bytes, MeshFormat::kPly, "scan.ply");
  ASSERT_TRUE(mesh) << mesh.error().message;
  EXPECT_EQ(mesh->n_faces(), 2u);
  EXPECT_EQ(mesh->triangles[1], (Triangle{1, 3, 2}));
}

TEST(PlyBinary, AFaceOffTheMeshIsNamedWithTheIdTheFileHolds) {
  // The second face's last id replaced: a negative id is reported as the file's signed number,
  // one past the vertices as itself, both naming the face.
  const std::string good = scanner_ply();
  const std::size_t last_id = good.size() - 1 - 4;  // before the second face's flags byte
  for (const std::int32_t id : {-1, 4}) {
    std::string bytes = good;
    std::memcpy(bytes.data() + last_id, &id, sizeof id);
    auto mesh = read_mesh_from_memory(bytes, MeshFormat::kPly, "scan.ply");
    ASSERT_FALSE(mesh);
    EXPECT_NE(mesh.error().message.find("face 1 refers to vertex " + std::to_string(id) + ", but the mesh has 4"),
              std::string::npos)
        << mesh.error().message;
  }
}

TEST(PlyBinary, TruncatedBodyIsAnErrorNamingTheFile) {
  std::string bytes = scanner_ply();
  bytes.resize(bytes.size() - 5);
  auto soup = read_binary_ply(bytes, "cut.ply");
  ASSERT_TRUE(soup.has_value());
  ASSERT_FALSE(*soup);
  EXPECT_NE(soup->error().message.find("cut.ply"), std::string::npos);
}

TEST(PlyBinary, OtherLayoutsAreLeftToOpenMesh) {
  std::string ascii = "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nend_header\n";
  EXPECT_FALSE(read_binary_ply(ascii, "a.ply").has_value());
  std::string doubles =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\n"
      "property double z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n";
  EXPECT_FALSE(read_binary_ply(doubles, "d.ply").has_value());
  std::string big =
      "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n";
  EXPECT_FALSE(read_binary_ply(big, "b.ply").has_value());
}

TEST(PlyBinary, AHostileFaceCountAllocatesNothing) {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nelement face 4000000000\nproperty list uchar int vertex_indices\nend_header\n";
  put(s, 0.0f);
  put(s, 0.0f);
  put(s, 0.0f);
  auto soup = read_binary_ply(s, "h.ply");
  ASSERT_TRUE(soup.has_value());
  EXPECT_FALSE(*soup);
}

}  // namespace
}  // namespace isocorr
