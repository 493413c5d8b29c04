#include "isocorr/matching/correspondence.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <array>
#include <cmath>
#include <set>

#include "isocorr/evaluation/evaluation.h"
#include "test_pairs.h"

namespace isocorr {
namespace {

MatchOptions with_samples(std::size_t n) {
  MatchOptions o;
  o.samples = n;
  return o;
}

using testing::evaluate;

TEST(Correspondence, VertexPermutedCopyIsMatchedExactly) {
  const auto pair = testing::permuted_creature(4, 0.4);
  MatchOptions options;
  options.samples = 60;
  auto r = match_meshes(pair.source, pair.target, options);
  ASSERT_TRUE(r) << r.error().message;
  const MapEvaluation ev = evaluate(pair, *r);
  EXPECT_LT(ev.D_grd, 0.01);
  EXPECT_EQ(ev.frac_err_above_0_1, 0.0);
  EXPECT_LT(r->d_iso, 0.01);
  EXPECT_TRUE(ev.is_bijection);
  EXPECT_TRUE(r->orientation_used);
  EXPECT_GT(r->orientation_score, 0.9);
}

TEST(Correspondence, BentPoseIsMatchedWithoutFlips) {
  const auto pair = testing::posed_creatures(5, 0.0, 1.0);
  MatchOptions options;
  options.samples = 60;
  auto r = match_meshes(pair.source, pair.target, options);
  ASSERT_TRUE(r) << r.error().message;
  const MapEvaluation ev = evaluate(pair, *r);
  EXPECT_LT(ev.D_grd, 0.05);
  EXPECT_LT(ev.frac_err_above_0_1, 0.1);
  EXPECT_GT(r->orientation_score, 0.5);
  EXPECT_EQ(r->matches.size(), 60u);
  EXPECT_LE(r->d_iso, r->ga_d_iso + 1e-12);  // adaptive sampling never makes D_iso worse here
}

TEST(Correspondence, AdaptiveSamplingRunsInStages) {
  const auto pair = testing::posed_creatures(5, 0.0, 1.0);
  MatchOptions options;
  options.samples = 60;
  for (const std::vector<double>& stages : {std::vector<double>{}, std::vector<double>{0.0},
                                            std::vector<double>{0.0, 0.4}}) {
    options.adaptive_stages = stages;
    auto r = match_meshes(pair.source, pair.target, options);
    ASSERT_TRUE(r) << r.error().message;
    const MapEvaluation ev = evaluate(pair, *r);
    EXPECT_LT(ev.D_grd, 0.05) << stages.size() << " stages";
    EXPECT_LT(ev.frac_err_above_0_1, 0.1);
    // Every stage of every cycle sweeps at least once.
    EXPECT_GE(r->adaptive_sweeps, options.adaptive_cycles * (stages.size() + 1));
    EXPECT_GE(r->candidate_rounds, options.adaptive_cycles);  // one re-assignment per cycle
  }
  options.adaptive_stages = {0.0, -0.1};
  auto bad = match_meshes(pair.source, pair.target, options);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(bad.error().message.find("stages"), std::string::npos) << bad.error().message;
  options.adaptive_stages = std::vector<double>(9, 0.0);
  EXPECT_FALSE(match_meshes(pair.source, pair.target, options));
  options.adaptive_stages = {};
  options.adaptive_cycles = 0;
  auto no_cycle = match_meshes(pair.source, pair.target, options);
  ASSERT_FALSE(no_cycle);
  EXPECT_NE(no_cycle.error().message.find("adaptive cycles"), std::string::npos) << no_cycle.error().message;
}

TEST(Correspondence, RemeshedCopyIsMatched) {
  // Level 4 and level 5 share their first 2562 vertices; the finer mesh has a different
  // triangulation.
  const testing::ShapePair pair = testing::posed_creatures(4, 0.0, 0.6, 5);
  MatchOptions options;
  options.samples = 50;
  auto r = match_meshes(pair.source, pair.target, options);
  ASSERT_TRUE(r) << r.error().message;
  const MapEvaluation ev = evaluate(pair, *r);
  EXPECT_LT(ev.D_grd, 0.06);
  EXPECT_LT(ev.frac_err_above_0_1, 0.1);
}

TEST(Correspondence, LandmarksAreTheFlipResolvedExtremitiesOnly) {
  const auto pair = testing::posed_creatures(4, 0.0, 0.8);
  MatchOptions options;
  options.samples = 100;  // the default; at 60 on this small creature one extremity lands a sample off
  options.landmarks_only = true;
  options.adaptive = false;
  auto r = match_meshes(pair.source, pair.target, options);
  ASSERT_TRUE(r) << r.error().message;
  // The creature has six limb tips (head, two arms, two legs, tail).
  EXPECT_GE(r->matches.size(), 5u);
  EXPECT_LE(r->matches.size(), 12u);
  EXPECT_EQ(r->generations, 0u);
  EXPECT_EQ(r->matches.size(), r->initial_bijection.size());
  for (std::size_t i = 0; i < r->matches.size(); ++i) {
    // The extremities of phi, matched as the map phi leads to matches them.
    EXPECT_EQ(r->matches[i].source_vertex, r->initial_bijection[i].first);
  }
  const MapEvaluation ev = evaluate(pair, *r);
  EXPECT_LT(ev.D_grd, 0.05);
  EXPECT_EQ(ev.frac_err_above_0_1, 0.0);
}

TEST(Correspondence, LandmarksOfLargeMeshesComeFromCoarseCopiesWithOriginalIds) {
  // Level 6: 40962 vertices, above kLandmarkCoarseAbove.
  const auto pair = testing::posed_creatures(6, 0.0, 0.8);
  ASSERT_GT(pair.source.n_vertices(), kLandmarkCoarseAbove);
  auto coarse = prepare_landmark_shape(pair.source, 100);
  ASSERT_TRUE(coarse) << coarse.error().message;
  ASSERT_EQ(coarse->original_vertex.size(), coarse->mesh.n_vertices());
  EXPECT_LT(coarse->mesh.n_vertices(), pair.source.n_vertices() / 2);
  EXPECT_EQ(coarse->report.n_vertices, pair.source.n_vertices());  // the original's report
  for (std::uint32_t v = 0; v < coarse->mesh.n_vertices(); ++v) {
    ASSERT_LT(coarse->original_vertex[v], pair.source.n_vertices());
    EXPECT_EQ(coarse->mesh.positions[v], pair.source.positions[coarse->original_vertex[v]]);
  }
  // A coarse shape serves landmarks only.
  MatchOptions full;  // 100 samples: at 60 the extremities of this fine creature match worse
  auto refused = match_prepared(*coarse, *coarse, full);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::kInvalidArgument);

  MatchOptions options = full;
  options.landmarks_only = true;
  options.adaptive = false;
  auto r = match_meshes(pair.source, pair.target, options);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_GE(r->matches.size(), 5u);
  for (std::size_t i = 0; i < r->matches.size(); ++i) {
    EXPECT_EQ(r->matches[i].source_vertex, r->initial_bijection[i].first);
  }
  const MapEvaluation ev = evaluate(pair, *r);  // on the full meshes, by their own ids
  // Samples here are ~0.08 apart: a landmark may be a sample off, none is on another limb
  // (those errors are 0.3 and more).
  EXPECT_LT(ev.D_grd, 0.06);
  for (double e : ev.errors) EXPECT_LT(e, 0.15);
}

TEST(Correspondence, ProgressReportsPhasesInOrderAndTheChosenAlternative) {
  struct Recorder : ProgressSink {
    std::vector<std::string> events;
    std::vector<BijectionChoiceStats> choices;
    std::uint32_t generations = 0, sweeps = 0;
    void phase_started(Phase p) override { events.push_back(std::string("start ") + phase_name(p)); }
    void phase_finished(Phase p, double) override { events.push_back(std::string("end ") + phase_name(p)); }
    void generation(Phase p, const GenerationStats& g) override {
      if (p == Phase::kGeneticAlgorithm) {
        EXPECT_EQ(g.generation, generations + 1);
        ++generations;
      }
    }
    void adaptive_iteration(const AdaptiveSamplingStats& a) override {
      EXPECT_EQ(a.iteration, sweeps + 1);  // one count across the adaptive-sampling stages
      sweeps = a.iteration;
    }
    void bijection_chosen(const BijectionChoiceStats& c) override {
      events.push_back("chosen");
      choices.push_back(c);
    }
  } rec;
  const auto pair = testing::posed_creatures(3, 0.0, 0.6);
  MatchOptions options;
  options.samples = 40;
  auto r = match_meshes(pair.source, pair.target, options, &rec);
  ASSERT_TRUE(r);
  const std::vector<std::string> expected = {"start geodesics", "end geodesics", "start initial_bijection",
                                             "end initial_bijection", "chosen", "start genetic_algorithm",
                                             "end genetic_algorithm", "start adaptive_sampling", "end adaptive_sampling"};
  EXPECT_EQ(rec.events, expected);
  ASSERT_EQ(rec.choices.size(), 1u);
  EXPECT_EQ(rec.choices[0].chosen, r->chosen_alternative);
  EXPECT_EQ(rec.choices[0].extremity_matches, r->initial_bijection.size());
  EXPECT_EQ(rec.choices[0].ambiguous, r->ambiguous_symmetry);
  EXPECT_EQ(rec.generations, r->generations);
  EXPECT_EQ(rec.sweeps, r->adaptive_sweeps);
}

TEST(Correspondence, HeatGeodesicsAreAnOption) {
  const auto pair = testing::permuted_creature(4);
  MatchOptions options;
  options.samples = 50;
  options.geodesics = GeodesicMethod::kHeat;
  auto r = match_meshes(pair.source, pair.target, options);
  ASSERT_TRUE(r) << r.error().message;
  const MapEvaluation ev = evaluate(pair, *r);  // judged with edge-path distances, as always
  EXPECT_LT(ev.D_grd, 0.01);
  // Not asserted: on the bent creature (long, stretched limb triangles) heat distances come
  // out ~10% short and the map fails (D_grd 0.36 at 50 samples); see docs/algorithm.md.
}

TEST(Correspondence, SameSeedSameResultAndThreadCountDoesNotMatter) {
  const auto pair = testing::posed_creatures(3, 0.2, 0.9);
  MatchOptions options;
  options.samples = 40;
  options.seed = 1234;
  options.threads = 1;
  auto a = match_meshes(pair.source, pair.target, options);
  options.threads = 2;
  auto b = match_meshes(pair.source, pair.target, options);
  ASSERT_TRUE(a && b);
  ASSERT_EQ(a->matches.size(), b->matches.size());
  for (std::size_t i = 0; i < a->matches.size(); ++i) {
    EXPECT_EQ(a->matches[i].source_vertex, b->matches[i].source_vertex);
    EXPECT_EQ(a->matches[i].target_vertex, b->matches[i].target_vertex);
  }
  EXPECT_EQ(a->d_iso, b->d_iso);
  EXPECT_EQ(a->seed, 1234u);
  EXPECT_EQ(a->generations, b->generations);
}

// Beyond 100 samples the loops that only run there take part (the GA's population held at
// 10 x kPopulationGenes, phi scored on the first 100 samples, adaptive sampling's shrunken radius,
// each match among its max_candidates_per_match nearest candidates), with the GA's bit rows and
// adaptive sampling's refresh of the rows a move can change: none may depend on the thread count.
TEST(Correspondence, BeyondAHundredSamplesTheThreadCountStillDoesNotMatter) {
  const auto pair = testing::posed_creatures(4, 0.1, 0.8);
  MatchOptions options;
  options.samples = 210;  // > kPopulationGenes, and ~3 N candidates > max_candidates_per_match
  options.seed = 7;
  options.restarts = 1;
  std::vector<MatchResult> runs;
  for (unsigned threads : {1u, 2u, 3u}) {
    options.threads = threads;
    auto r = match_meshes(pair.source, pair.target, options);
    ASSERT_TRUE(r) << r.error().message;
    runs.push_back(std::move(*r));
  }
  ASSERT_GT(runs[0].adaptive_moves, 0u);  // the adaptive loops ran, not just the GA
  for (std::size_t k = 1; k < runs.size(); ++k) {
    ASSERT_EQ(runs[0].matches.size(), runs[k].matches.size());
    for (std::size_t i = 0; i < runs[0].matches.size(); ++i) {
      EXPECT_EQ(runs[0].matches[i].source_vertex, runs[k].matches[i].source_vertex) << i;
      EXPECT_EQ(runs[0].matches[i].target_vertex, runs[k].matches[i].target_vertex) << i;
    }
    EXPECT_EQ(runs[0].d_iso, runs[k].d_iso);
    EXPECT_EQ(runs[0].generations, runs[k].generations);
    EXPECT_EQ(runs[0].adaptive_moves, runs[k].adaptive_moves);
    EXPECT_EQ(runs[0].candidate_moves, runs[k].candidate_moves);
    EXPECT_EQ(runs[0].initial_bijection, runs[k].initial_bijection);
  }
}

TEST(Correspondence, MatchesAreABijectionWithPerMatchConfidence) {
  const auto pair = testing::posed_creatures(3, 0.0, 0.5);
  MatchOptions options;
  options.samples = 40;
  options.adaptive = false;
  auto r = match_meshes(pair.source, pair.target, options);
  ASSERT_TRUE(r);
  std::set<std::uint32_t> s, t;
  double mean = 0;
  for (const Match& m : r->matches) {
    s.insert(m.source_vertex);
    t.insert(m.target_vertex);
    EXPECT_GE(m.d_iso, 0);
    mean += m.d_iso;
  }
  EXPECT_EQ(s.size(), 40u);
  EXPECT_EQ(t.size(), 40u);
  EXPECT_NEAR(mean / 40, r->d_iso, 1e-9);
  EXPECT_FALSE(r->adaptive);
}

TEST(Correspondence, SampleSetsGiveTheSameMatchesAsMeshes) {
  const auto pair = testing::posed_creatures(3, 0.0, 0.7);
  auto s = prepare_shape(pair.source, 40);
  auto t = prepare_shape(pair.target, 40);
  ASSERT_TRUE(s && t);
  MatchOptions options;
  options.samples = 40;
  options.adaptive = false;
  // Matrices carry no surface areas: they are compared by diameter, as the mesh run must be.
  options.distance_scale = DistanceScale::kDiameter;
  // Without meshes there is no orientation, so compare against a mesh run that cannot use it.
  PreparedShape s2 = *s, t2 = *t;
  s2.normals.trusted = false;
  auto from_meshes = match_prepared(s2, t2, options);
  auto from_matrices = match_sample_sets(s->samples, t->samples, options);
  ASSERT_TRUE(from_meshes && from_matrices);
  for (std::size_t i = 0; i < 40; ++i) {
    EXPECT_EQ(from_meshes->matches[i].target_vertex, from_matrices->matches[i].target_vertex);
  }
  EXPECT_FALSE(from_matrices->warnings.empty());  // orientation unknown is said
  options.distance_scale = DistanceScale::kArea;
  auto area = match_sample_sets(s->samples, t->samples, options);
  ASSERT_TRUE(area);
  EXPECT_EQ(area->distance_scale, "diameter");
}

TEST(Correspondence, BadOptionsAndInputsAreErrors) {
  const auto pair = testing::posed_creatures(2);
  MatchOptions options;
  options.samples = 2;
  auto r = match_meshes(pair.source, pair.target, options);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  options.samples = 5000;
  r = match_meshes(pair.source, pair.target, options);  // 162 vertices only
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("largest connected component"), std::string::npos) << r.error().message;
  auto s = prepare_shape(pair.source, 20);
  auto t = prepare_shape(pair.target, 20);
  options.samples = 20;
  options.adaptive = true;
  auto m = match_sample_sets(s->samples, t->samples, options);
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("adaptive sampling needs meshes"), std::string::npos);
  MatchOptions sweeps;
  sweeps.selection.ambiguous_screening_sweeps = 101;
  const Status bad = validate_options(sweeps);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("ambiguous screening sweeps"), std::string::npos);
}

TEST(Correspondence, CancelStopsTheJob) {
  const auto pair = testing::posed_creatures(3);
  CancelToken cancel;
  cancel.cancel();
  auto r = match_meshes(pair.source, pair.target, with_samples(30), nullptr, &cancel);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kCancelled);
}

TEST(Correspondence, LargestComponentIsUsedAndSaid) {
  auto pair = testing::posed_creatures(3, 0.0, 0.5);
  // A small floating sphere far away in the target.
  const TriangleMesh blob = icosphere(1);
  const auto offset = static_cast<std::uint32_t>(pair.target.n_vertices());
  for (auto p : blob.positions) pair.target.positions.push_back({p[0] * 0.1 + 20, p[1] * 0.1, p[2] * 0.1});
  for (auto t : blob.triangles) pair.target.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  auto prepared = prepare_pair(pair.source, pair.target, testing::preparation(40));
  ASSERT_TRUE(prepared);
  EXPECT_EQ(prepared->second.report.n_components, 2u);
  auto r = match_prepared(prepared->first, prepared->second, with_samples(40));
  ASSERT_TRUE(r);
  for (const Match& m : r->matches) EXPECT_LT(m.target_vertex, offset);
}

}  // namespace
}  // namespace isocorr

namespace isocorr {
namespace {

TEST(Correspondence, MemoryEstimateCoversWhatPreparationHoldsAndGrowsWithTheJob) {
  const TriangleMesh mesh = make_creature({.subdivisions = 4});
  MatchOptions options;
  options.samples = 150;
  auto shape = prepare_shape(mesh, options.samples);
  ASSERT_TRUE(shape) << shape.error().message;
  const std::size_t estimate = estimate_match_bytes(mesh.n_vertices(), mesh.n_vertices(), options);
  EXPECT_GE(estimate, 2 * shape->bytes()) << "both prepared shapes fit in the estimate";
  EXPECT_LT(estimate, 20 * shape->bytes() + (std::size_t{64} << 20)) << "and it is not absurdly above them";
  MatchOptions more = options;
  more.samples = 300;
  EXPECT_GT(estimate_match_bytes(mesh.n_vertices(), mesh.n_vertices(), more), estimate);
  EXPECT_GT(estimate_match_bytes(2 * mesh.n_vertices(), mesh.n_vertices(), options), estimate);
  MatchOptions landmarks = options;
  landmarks.landmarks_only = true;
  EXPECT_LT(estimate_match_bytes(mesh.n_vertices(), mesh.n_vertices(), landmarks), estimate);
  // A part onto its whole: more than the pair as counted, more with a finer second whole, and
  // its landmarks (a full match, with the landmark preparations still held) more still.
  const std::size_t part = estimate_part_match_bytes(mesh.n_vertices(), mesh.n_vertices(), options.samples, options);
  EXPECT_GT(part, estimate);
  EXPECT_GT(estimate_part_match_bytes(mesh.n_vertices(), mesh.n_vertices(), 4 * options.samples, options), part);
  EXPECT_GT(estimate_part_match_bytes(mesh.n_vertices(), mesh.n_vertices(), options.samples, landmarks), part);
}

}  // namespace
}  // namespace isocorr

namespace isocorr {
namespace {

TriangleMesh scaled(TriangleMesh mesh, double factor) {
  for (auto& p : mesh.positions) p = {p[0] * factor, p[1] * factor, p[2] * factor};
  return mesh;
}

TEST(Correspondence, DistancesAreComparedBySurfaceAreaAndTheScaleIsReported) {
  const auto pair = testing::posed_creatures(3, 0.0, 0.5);
  auto area = match_meshes(pair.source, pair.target, with_samples(40));
  ASSERT_TRUE(area) << area.error().message;
  EXPECT_EQ(area->distance_scale, "area");
  EXPECT_GT(area->distance_scale_ratio, 0.9);
  EXPECT_LT(area->distance_scale_ratio, 1.1);
  EXPECT_LT(evaluate(pair, *area).D_grd, 0.05);

  MatchOptions paper = with_samples(40);
  paper.distance_scale = DistanceScale::kDiameter;
  auto diameter = match_meshes(pair.source, pair.target, paper);
  ASSERT_TRUE(diameter) << diameter.error().message;
  EXPECT_EQ(diameter->distance_scale, "diameter");
  EXPECT_EQ(diameter->distance_scale_ratio, 1.0);
  EXPECT_LT(evaluate(pair, *diameter).D_grd, 0.05);

  // A uniformly scaled copy has the same shape at any scale: ratio 1, the map exact.
  auto copy = testing::permuted_creature(3, 0.4);
  copy.target = scaled(copy.target, 3.0);
  auto r = match_meshes(copy.source, copy.target, with_samples(40));
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->distance_scale, "area");
  EXPECT_NEAR(r->distance_scale_ratio, 1.0, 1e-3);
  EXPECT_LT(evaluate(copy, *r).D_grd, 0.01);
  // Reported D_iso is the paper's (each shape by its own diameter), whatever the scale.
  EXPECT_LT(r->d_iso, 0.01);
  // The very same mesh: ratio exactly 1, and still said to be the area scale.
  auto same = match_meshes(copy.source, copy.source, with_samples(30));
  ASSERT_TRUE(same) << same.error().message;
  EXPECT_EQ(same->distance_scale, "area");
  EXPECT_EQ(same->distance_scale_ratio, 1.0);
}

TEST(Correspondence, AreaScaleFallsBackToDiametersWhenTheAreasDisagree) {
  auto pair = testing::posed_creatures(3, 0.0, 0.5);
  // A partial target: every face with a vertex on one side of the centre is cut away.
  double cx = 0;
  for (const auto& p : pair.target.positions) cx += p[0];
  cx /= static_cast<double>(pair.target.n_vertices());
  std::vector<std::array<std::uint32_t, 3>> kept;
  for (const auto& t : pair.target.triangles) {
    bool keep = true;
    for (std::uint32_t v : t) keep = keep && pair.target.positions[v][0] < cx;
    if (keep) kept.push_back(t);
  }
  ASSERT_LT(kept.size(), pair.target.triangles.size() * 3 / 4);
  pair.target.triangles = kept;
  // Partial matching off: the areas disagree, and the paper's normalisation is kept.
  MatchOptions off = with_samples(30);
  off.partial = PartialMode::kOff;
  auto r = match_meshes(pair.source, pair.target, off);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->distance_scale, "diameter");
  EXPECT_EQ(r->distance_scale_ratio, 1.0);
  EXPECT_EQ(r->partial.part, "none");
  bool said = false;
  for (const auto& w : r->warnings) said = said || w.find("partial") != std::string::npos;
  EXPECT_TRUE(said);
  // By default the cut target is found to be the part, and distances are compared in mesh units.
  auto automatic = match_meshes(pair.source, pair.target, with_samples(30));
  ASSERT_TRUE(automatic) << automatic.error().message;
  EXPECT_EQ(automatic->partial.part, "target");
  EXPECT_EQ(automatic->distance_scale, "units");
}

TEST(Correspondence, AreaScaleCountsOnlyTheMatchedComponent) {
  const auto pair = testing::posed_creatures(3, 0.0, 0.5);
  auto plain = match_meshes(pair.source, pair.target, with_samples(30));
  ASSERT_TRUE(plain) << plain.error().message;
  // A large floating shell beside the target (fewer vertices, so not the matched component).
  auto target = pair.target;
  const TriangleMesh shell = icosphere(1);
  const auto offset = static_cast<std::uint32_t>(target.n_vertices());
  for (auto p : shell.positions) target.positions.push_back({p[0] * 50 + 200, p[1] * 50, p[2] * 50});
  for (auto t : shell.triangles) target.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  auto r = match_meshes(pair.source, target, with_samples(30));
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->distance_scale, "area");
  EXPECT_DOUBLE_EQ(r->distance_scale_ratio, plain->distance_scale_ratio);
}

}  // namespace
}  // namespace isocorr

namespace isocorr {
namespace {

// An ambiguous unscreened choice is screened after all (short adaptive-sampling runs per
// finalist), and the result says so; a clear one is not.
TEST(Correspondence, AmbiguousChoicesOfPhiAreScreened) {
  // A torus and a vertex-shuffled copy: its symmetries give several distinct, equally good maps.
  testing::ShapePair pair;
  pair.source = torus(1.0, 0.4, 48, 24);
  const PermutedMesh shuffled = permute_vertices(pair.source, 5);
  pair.target = shuffled.mesh;
  pair.gt.target_of_source.assign(shuffled.new_id.begin(), shuffled.new_id.end());
  MatchOptions options = with_samples(40);
  options.adaptive = false;
  options.selection.finalist_ratio = 100;     // several finalists
  options.selection.ambiguity_threshold = 100;  // every choice counts as ambiguous
  options.restarts = 1;                          // the screened choice itself, not restarts
  auto screened = match_meshes(pair.source, pair.target, options);
  ASSERT_TRUE(screened) << screened.error().message;
  ASSERT_GE(screened->alternatives.size(), 2u);
  EXPECT_TRUE(screened->screened_because_ambiguous);
  for (const auto& a : screened->alternatives) {
    EXPECT_TRUE(std::isfinite(a.screened_d_iso));
    EXPECT_EQ(a.target_vertices.size(), 40u);
  }
  // The lowest screened score (D_iso + area term) wins.
  const auto score = [&](const ScreenedAlternative& a) {
    return a.screened_d_iso + options.selection.area_weight * a.area_mismatch;
  };
  double best = 1e9, chosen = -1;
  for (const auto& a : screened->alternatives) {
    best = std::min(best, score(a));
    if (a.chosen) chosen = score(a);
  }
  EXPECT_EQ(chosen, best);

  options.selection.ambiguous_screening_sweeps = 0;
  auto unscreened = match_meshes(pair.source, pair.target, options);
  ASSERT_TRUE(unscreened) << unscreened.error().message;
  EXPECT_FALSE(unscreened->screened_because_ambiguous);
  for (const auto& a : unscreened->alternatives) EXPECT_TRUE(std::isnan(a.screened_d_iso));

  options.selection.ambiguous_screening_sweeps = 3;
  options.selection.ambiguity_threshold = 0;  // nothing is ambiguous
  auto clear = match_meshes(pair.source, pair.target, options);
  ASSERT_TRUE(clear) << clear.error().message;
  EXPECT_FALSE(clear->screened_because_ambiguous);
}

}  // namespace
}  // namespace isocorr
