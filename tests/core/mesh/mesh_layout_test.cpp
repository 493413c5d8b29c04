// Hostile and broken files must be refused before OpenMesh sees them (its readers loop,
// abort or overrun on them), with a message naming the problem.
#include "isocorr/mesh/mesh_layout.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "isocorr/mesh/mesh_io.h"

namespace isocorr {
namespace {

const std::string kTriangleOff = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";

std::string ply_header(const std::string& format, int vertices, int faces) {
  return "ply\nformat " + format + " 1.0\nelement vertex " + std::to_string(vertices) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
         std::to_string(faces) + "\nproperty list uchar int vertex_indices\nend_header\n";
}

// A binary little-endian PLY triangle; `corners` is the list length written for the face.
std::string binary_ply(int declared_faces, std::uint8_t corners, int written_faces = 1) {
  std::string s = ply_header("binary_little_endian", 3, declared_faces);
  const float xyz[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  s.append(reinterpret_cast<const char*>(xyz), sizeof xyz);
  for (int f = 0; f < written_faces; ++f) {
    s.push_back(static_cast<char>(corners));
    const std::int32_t ids[3] = {0, 1, 2};
    s.append(reinterpret_cast<const char*>(ids), sizeof ids);
  }
  return s;
}

void expect_refused(const Status& s, const std::string& fragment) {
  ASSERT_FALSE(s) << "expected an error mentioning '" << fragment << "'";
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(s.error().message.find(fragment), std::string::npos) << s.error().message;
}

TEST(MeshLayout, AcceptsWellFormedFiles) {
  EXPECT_TRUE(check_off_layout(kTriangleOff, "t.off"));
  EXPECT_TRUE(check_off_layout("# comment\nCOFF 3 1 0\n0 0 0 255 0 0 255\n1 0 0 1 2 3 4\n0 1 0 1 1 1 1\n3 0 1 2 # end\n", "c.off"));
  EXPECT_TRUE(check_ply_layout(ply_header("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "a.ply"));
  EXPECT_TRUE(check_ply_layout(binary_ply(1, 3), "b.ply"));
}

TEST(MeshLayout, OffHeadersThatLieAreRefused) {
  expect_refused(check_off_layout("OFF\n1000000000 1 0\n0 0 0\n", "x"), "vertex 1 of the 1000000000");
  expect_refused(check_off_layout("OFF\n3 1000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "x"), "face 1 of the 1000000000");
  expect_refused(check_off_layout("OFF\n-5 -5 0\n", "x"), "invalid vertex count '-5'");
  expect_refused(check_off_layout("OFF\n3 1 0\n0 0\n", "x"), "fewer than 3 coordinates");
  expect_refused(check_off_layout("\x01\x02garbage\xff", "x"), "not an OFF file");
  expect_refused(check_off_layout("4OFF\n3 1 0\n", "x"), "not supported");
  expect_refused(check_off_layout("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n9999999993 0 1 2\n", "x"), "invalid corner count");
  expect_refused(check_off_layout("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "x"), "fewer than its 3 vertex ids");
  expect_refused(check_off_layout("OFF\n2 1\n0 0 0\n1 0 0\n0 1 0\n9999999993 0 1 2\n", "x"), "only 2 counts");
  expect_refused(check_off_layout("OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "x"), "vertex, face and edge counts");
  expect_refused(check_off_layout("OFF 3\n0 0 0\n", "x"), "only 1 counts");
  expect_refused(check_off_layout("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "x"), "invalid vertex id '-1'");
  expect_refused(check_off_layout("OFF\n", "x"), "lacks the vertex, face and edge counts");
  expect_refused(check_off_layout("OFF\n3 1 0\n0 0 0\n1 0 zero\n0 1 0\n3 0 1 2\n", "x"), "'zero' that is not a number");
}

TEST(MeshLayout, PlyHeadersThatLieAreRefused) {
  expect_refused(check_ply_layout("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nnd_header\n", "x"), "unexpected keyword");
  expect_refused(check_ply_layout("ply\nformat ascii 1.0\nelement vertex\nend_header\n", "x"), "non-negative count");
  expect_refused(check_ply_layout("ply\nformat ascii 1.0\nelement vertex 3\nproperty \n", "x"), "needs a type and a name");
  expect_refused(check_ply_layout("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n", "x"), "no end_header");
  expect_refused(check_ply_layout("ply\nformat ascii 1.0\nelement vertex 3\nproperty quad x\nend_header\n", "x"), "unknown property type");
  expect_refused(check_ply_layout("ply\nformat ascii 1.0\nelement edge 3\nend_header\n", "x"), "element 'edge' is not supported");
  expect_refused(check_ply_layout("ply\nformat utf8 1.0\nend_header\n", "x"), "unknown format");
  expect_refused(check_ply_layout("ply\nformat ascii \xd5\xd1\nend_header\n", "x"), "version must be 1.0");
  expect_refused(check_ply_layout("garbage", "x"), "not a PLY file");
  expect_refused(check_ply_layout(ply_header("ascii", 1000000000, 1) + "0 0 0\n", "x"), "ends inside vertex 1 of 1000000000");
  expect_refused(check_ply_layout(ply_header("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n200 0 1 2\n", "x"), "ends inside face 0");
  expect_refused(check_ply_layout(ply_header("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n-3 0 1 2\n", "x"), "invalid list length");
  expect_refused(check_ply_layout(ply_header("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2-1\n", "x"), "'2-1', which is not a number");
  expect_refused(check_ply_layout(ply_header("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 1.5\n", "x"), "'1.5', which is not a number");
  expect_refused(check_ply_layout(binary_ply(1000000000, 3), "x"), "ends inside face 1 of 1000000000");
  expect_refused(check_ply_layout(binary_ply(1, 200), "x"), "ends inside face 0");
  std::string truncated = binary_ply(1, 3);
  truncated.resize(truncated.size() - 5);
  expect_refused(check_ply_layout(truncated, "x"), "ends inside face 0");
  expect_refused(check_ply_layout("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                 "element face 1\nproperty list uchar int vertex_indices\nend_header\n", "x"),
                 "no 'z' property");
}

TEST(MeshLayout, ObjReferencesMustNameDefinedElements) {
  EXPECT_TRUE(check_obj_layout("o x\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2//1 -1\n", "ok.obj"));
  expect_refused(check_obj_layout("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "x"), "does not name an element");
  expect_refused(check_obj_layout("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "x"), "does not name an element");
  expect_refused(check_obj_layout("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", "x"), "does not name an element");
  expect_refused(check_obj_layout("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/5 2 3\n", "x"), "does not name an element");
  expect_refused(check_obj_layout("v 0 0\n", "x"), "needs 3 numbers");
  expect_refused(check_obj_layout("v 0 0 zero\n", "x"), "not a number");
  expect_refused(check_obj_layout("v 0 0 0\nv 1 0 0\nf 1 2\n", "x"), "at least three vertices");
  expect_refused(check_obj_layout("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n", "x"), "malformed");
}

TEST(MeshLayout, NonFiniteTokensAreFoundByLine) {
  EXPECT_EQ(line_with_non_finite_number("1 2 3\n4 nan 6\n"), 2u);
  EXPECT_EQ(line_with_non_finite_number("# nan here is a comment\n1 2 3\n"), std::nullopt);
  EXPECT_EQ(line_with_non_finite_number("1 -inf 3\n"), 1u);
  // Every spelling strtod turns into a non-finite value, and only those.
  EXPECT_EQ(line_with_non_finite_number("0 0 0\n1 +INF 2\n"), 2u);
  EXPECT_EQ(line_with_non_finite_number("0 0 0\n1 Infinity 2\n"), 2u);
  EXPECT_EQ(line_with_non_finite_number("0 0 0\n1 NaN(7) 2\n"), 2u);
  EXPECT_EQ(line_with_non_finite_number("1 2 3\n0 0 0\n4 1e999 6\n"), 3u);    // overflow
  EXPECT_EQ(line_with_non_finite_number("1 2 3\n0 0 0\n4 -1E+400 6\n"), 3u);  // overflow
  EXPECT_EQ(line_with_non_finite_number("1 2 3\n0 0 0\n4 0x1p99999 6\n"), 3u);
  EXPECT_EQ(line_with_non_finite_number("1e-999 2.5e3 -3E-2 +4e1 0x1p3 12345678901234567890\n"), std::nullopt);
  EXPECT_EQ(line_with_non_finite_number("information 1 2\n"), std::nullopt);  // a word, not a number
}

TEST(MeshLayout, BinaryStlIsRecognisedByItsExactSize) {
  std::string stl(84 + 50, '\0');
  const std::uint32_t one = 1;
  std::memcpy(stl.data() + 80, &one, sizeof one);
  EXPECT_TRUE(looks_binary_stl(stl));
  stl.push_back('\0');
  EXPECT_FALSE(looks_binary_stl(stl));
  EXPECT_FALSE(looks_binary_stl("solid x\nendsolid x\n"));
}

// OpenMesh's readers keep per-file state in process-wide singletons; read_mesh_from_memory
// must still be safe to call from many threads at once (the daemon does).
TEST(MeshLayout, ConcurrentReadsOfEveryFormatAgree) {
  const std::string ascii_ply = ply_header("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  const std::string bin_ply = binary_ply(1, 3);
  std::vector<std::thread> threads;
  std::vector<int> failures(8, 0);
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 200; ++i) {
        const auto a = read_mesh_from_memory(t % 2 ? ascii_ply : bin_ply, MeshFormat::kPly, "p");
        const auto b = read_mesh_from_memory(kTriangleOff, MeshFormat::kOff, "o");
        if (!a || !b || a->n_faces() != 1 || b->n_faces() != 1) ++failures[static_cast<std::size_t>(t)];
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int f : failures) EXPECT_EQ(f, 0);
}

}  // namespace
}  // namespace isocorr
