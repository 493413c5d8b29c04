// Runs the real isocorr binary and checks what a user or a script sees: exit codes, one-line
// errors on stderr, the summary, and the files it writes.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "../command_run.h"

namespace {

namespace fs = std::filesystem;

using isocorr::testing::CommandResult;
using isocorr::testing::slurp;

class Cli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("isocorr_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    // Two poses of the procedural creature, and a vertex-shuffled copy with its ground truth.
    ASSERT_EQ(run({"generate", "creature", (dir_ / "a.off").string(), "--level", "3"}).code, 0);
    ASSERT_EQ(run({"generate", "creature", (dir_ / "b.ply").string(), "--level", "3", "--pose", "0.8", "--binary"}).code, 0);
    ASSERT_EQ(run({"generate", "creature", (dir_ / "p.off").string(), "--level", "3", "--permute", "5",
                   "--gt-out", (dir_ / "p.gt").string()}).code, 0);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static CommandResult run(const std::vector<std::string>& args) {
    return isocorr::testing::run_command(ISOCORR_BINARY, args, dir_);
  }
  static std::string path(const std::string& name) { return (dir_ / name).string(); }
  static fs::path dir_;
};
fs::path Cli::dir_;

TEST_F(Cli, MatchPrintsASummaryAndWritesPairsAndJson) {
  const CommandResult r = run({"match", path("a.off"), path("b.ply"), "--samples", "40", "--seed", "9", "--pairs",
                     path("ab.pairs"), "--json", path("ab.json"), "--gt-identity"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("D_iso"), std::string::npos);
  EXPECT_NE(r.out.find("seed 9"), std::string::npos);
  EXPECT_NE(r.out.find("D_grd"), std::string::npos);
  EXPECT_EQ(r.err, "");  // stderr is not a terminal: no progress line
  std::ifstream pairs(path("ab.pairs"));
  std::string line;
  int data_lines = 0, comments = 0;
  while (std::getline(pairs, line)) (line.rfind("#", 0) == 0 ? comments : data_lines)++;
  EXPECT_EQ(data_lines, 40);
  EXPECT_GE(comments, 1);
  const auto j = nlohmann::json::parse(slurp(path("ab.json")));
  EXPECT_EQ(j["seed"], 9);
  EXPECT_EQ(j["matches"].size(), 40u);
  EXPECT_TRUE(j["matches"][0].contains("d_iso"));
  EXPECT_TRUE(j["times"].contains("genetic_algorithm"));
  // 40 samples on a coarse, bent creature: sample spacing alone puts D_grd near 0.06-0.07;
  // a flipped or scrambled map lands above 0.25.
  EXPECT_LT(j["evaluation"]["D_grd"].get<double>(), 0.1);
}

TEST_F(Cli, DropOutliersLeavesThemOutOfThePairsFileAndSaysSo) {
  const CommandResult r = run({"match", path("a.off"), path("b.ply"), "--samples", "40", "--outlier-factor", "1.5",
                               "--drop-outliers", "--pairs", path("in.pairs"), "--json", path("in.json")});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(path("in.json")));
  const std::size_t outliers = j["outliers"]["count"].get<std::size_t>();
  EXPECT_GT(outliers, 0u);  // 1.5x the mean always catches some on a bent creature
  std::size_t marked = 0;
  for (const auto& m : j["matches"]) marked += m["outlier"].get<bool>() ? 1 : 0;
  EXPECT_EQ(marked, outliers);
  EXPECT_EQ(j["matches"].size(), 40u);  // the JSON keeps every match, marked
  std::ifstream pairs(path("in.pairs"));
  std::string line;
  std::size_t data_lines = 0;
  bool said = false;
  while (std::getline(pairs, line)) {
    if (line.rfind("#", 0) == 0) {
      said = said || line.find("outlier matches left out") != std::string::npos;
    } else {
      ++data_lines;
    }
  }
  EXPECT_TRUE(said);
  EXPECT_EQ(data_lines, 40u - outliers);
  EXPECT_NE(r.out.find("outliers:"), std::string::npos);
}

TEST_F(Cli, LandmarksWritesOnlyTheExtremityMatches) {
  const CommandResult r = run({"match", path("a.off"), path("b.ply"), "--samples", "40", "--landmarks",
                               "--pairs", path("lm.pairs"), "--json", path("lm.json")});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("landmarks:"), std::string::npos);
  const auto j = nlohmann::json::parse(slurp(path("lm.json")));
  EXPECT_EQ(j["matches"].size(), j["initial_bijection"]["matches"].size());
  EXPECT_LT(j["matches"].size(), 13u);
  EXPECT_EQ(j["generations"], 0);
}

TEST_F(Cli, RenderWritesAPictureAndColouredMeshes) {
  ASSERT_EQ(run({"match", path("a.off"), path("b.ply"), "--samples", "30", "--pairs", path("r.pairs"), "--dense",
                 path("rd.pairs")}).code, 0);
  CommandResult r = run({"render", path("a.off"), path("b.ply"), path("r.pairs"), "--png", path("r.png"), "--ply",
                         path("r"), "--width", "320", "--height", "160"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_GT(fs::file_size(path("r.png")), 1000u);
  EXPECT_TRUE(fs::exists(path("r_source.ply")));
  EXPECT_TRUE(fs::exists(path("r_target.ply")));
  r = run({"render", path("a.off"), path("b.ply"), path("rd.pairs"), "--png", path("rd.png")});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("dense colouring"), std::string::npos);
  r = run({"render", path("a.off"), path("b.ply"), path("r.pairs")});
  EXPECT_EQ(r.code, 3);  // nothing to write
  std::ofstream(path("far.pairs")) << "0 999999\n";
  r = run({"render", path("a.off"), path("b.ply"), path("far.pairs"), "--png", path("far.png")});
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("refers to a vertex"), std::string::npos) << r.err;
}

TEST_F(Cli, EvalAgreesWithMatchAndReadsGroundTruthFiles) {
  ASSERT_EQ(run({"match", path("a.off"), path("p.off"), "--samples", "30", "--pairs", path("ap.pairs"),
                 "--json", path("ap.json"), "--gt", path("p.gt")}).code, 0);
  const CommandResult r = run({"eval", path("a.off"), path("p.off"), path("ap.pairs"), "--gt", path("p.gt")});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto e = nlohmann::json::parse(r.out);
  const auto m = nlohmann::json::parse(slurp(path("ap.json")));
  EXPECT_NEAR(e["D_grd"].get<double>(), m["evaluation"]["D_grd"].get<double>(), 1e-6);
  EXPECT_NEAR(e["D_iso"].get<double>(), m["D_iso"].get<double>(), 1e-5);
  EXPECT_LT(e["D_grd"].get<double>(), 0.01);  // an exact isometry
  EXPECT_EQ(e["n_matches"], 30);
}

TEST_F(Cli, ErrorsAreOneLineOnStderrWithDistinctExitCodes) {
  CommandResult r = run({"match", path("missing.off"), path("a.off")});
  EXPECT_EQ(r.code, 4);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("isocorr: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("missing.off"), std::string::npos);

  std::ofstream(path("quad.off")) << "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
  r = run({"match", path("quad.off"), path("a.off")});
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("only triangle meshes"), std::string::npos) << r.err;

  r = run({"match", path("a.off"), path("b.ply"), "--samples", "100000"});
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.err.find("samples"), std::string::npos) << r.err;

  r = run({"match", path("a.off")});
  EXPECT_EQ(r.code, 2);
  r = run({"frobnicate"});
  EXPECT_EQ(r.code, 2);
  r = run({"eval", path("a.off"), path("b.ply"), path("missing.pairs")});
  EXPECT_EQ(r.code, 4);
}

// isocorr runs the in-process commands itself and hands every other command line to the
// isocorr-remote beside it (cli.h): a copy alone still matches, and says what is missing for the rest.
TEST_F(Cli, RemoteCommandLinesGoToIsocorrRemoteBesideIt) {
  CommandResult r = run({"list"});
  EXPECT_EQ(r.code, 3) << r.err;  // isocorr-remote's own answer: no --server given
  EXPECT_NE(r.err.find("--server"), std::string::npos) << r.err;
  r = run({"--help"});
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("submit"), std::string::npos) << r.out;  // the remote commands are listed

  const fs::path alone = dir_ / "alone";
  fs::create_directories(alone);
  fs::copy_file(ISOCORR_BINARY, alone / "isocorr", fs::copy_options::overwrite_existing);
  r = isocorr::testing::run_command((alone / "isocorr").string(), {"match", path("a.off"), path("b.ply"), "--landmarks",
                                                                  "--quiet"}, dir_);
  EXPECT_EQ(r.code, 0) << r.err;
  r = isocorr::testing::run_command((alone / "isocorr").string(), {"list"}, dir_);
  EXPECT_EQ(r.code, 5);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find((alone / "isocorr-remote").string()), std::string::npos) << r.err;
  r = isocorr::testing::run_command((alone / "isocorr").string(), {"match", path("a.off"), path("b.ply"),
                                                                  "--server", "127.0.0.1:1"}, dir_);
  EXPECT_EQ(r.code, 5);
  EXPECT_NE(r.err.find("isocorr-remote"), std::string::npos) << r.err;
}

}  // namespace
