// The pipeline on a part and its whole (matcher.h, partiality.h): found either way round, matched
// from the part, reported in the caller's direction; restarts; a dense map refused when the
// target is the part.
#include <atomic>
#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "isocorr/evaluation/evaluation.h"
#include "isocorr/matching/confidence.h"
#include "isocorr/matching/confidence_model.h"
#include "isocorr/matching/correspondence.h"
#include "isocorr/matching/matcher.h"
#include "isocorr/matching/partiality.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "test_pairs.h"

namespace isocorr {
namespace {

// A creature cut to 80% of its extent along y, 79% of its area (the part, with exact ground
// truth into the other pose: the creature's poses share vertex ids), and the whole creature in
// another pose. Deeper cuts (55-70% of the area) fail for some seeds: docs/algorithm.md.
struct PartAndWhole {
  TriangleMesh part, whole;
  GroundTruth part_to_whole, whole_to_part;
};

PartAndWhole part_and_whole() {
  PartAndWhole p;
  const TriangleMesh posed = make_creature({.subdivisions = 4, .pose = 0.0});
  p.whole = make_creature({.subdivisions = 4, .pose = 0.6});
  const auto cut = testing::cut_mesh(posed, 1, 0.8);
  p.part = cut.part;
  p.part_to_whole.target_of_source.assign(cut.old_of_new.begin(), cut.old_of_new.end());
  p.whole_to_part.target_of_source.assign(cut.new_of_old.begin(), cut.new_of_old.end());
  return p;
}

// A caller's preparer (MatcherSetup::prepare) that counts its calls and keeps the last sample
// count asked for.
struct CountingSetup {
  std::atomic<int> calls{0};
  std::atomic<std::size_t> asked{0};
  MatcherSetup setup;
  CountingSetup() {
    setup.prepare = [this](const PreparedShape& shape, const MatchOptions& with, const CancelToken* cancel) {
      ++calls;
      asked = with.samples;
      auto prepared = prepare_for_match(shape.mesh, with, cancel);
      if (!prepared) return Result<std::shared_ptr<const PreparedShape>>(prepared.error());
      return Result<std::shared_ptr<const PreparedShape>>(std::make_shared<const PreparedShape>(std::move(*prepared)));
    };
  }
};

MatchOptions options(std::size_t samples = 60) {
  MatchOptions o;
  o.samples = samples;
  return o;
}

VertexPairs pairs_of(const MatchResult& r) {
  VertexPairs out;
  for (const Match& m : r.matches) {
    out.source.push_back(m.source_vertex);
    out.target.push_back(m.target_vertex);
  }
  return out;
}

TEST(PartialMatching, APartMatchesOntoItsWholeEitherWayRound) {
  const PartAndWhole p = part_and_whole();
  auto forward = match_meshes(p.part, p.whole, options());
  ASSERT_TRUE(forward) << forward.error().message;
  EXPECT_EQ(forward->partial.part, "source");
  EXPECT_EQ(forward->distance_scale, "units");
  EXPECT_GT(forward->partial.source_openness, kOpenSurface);
  EXPECT_LT(forward->partial.area_ratio, 0.9);
  // The whole's samples the part does not cover are named, and they are a real share.
  EXPECT_FALSE(forward->partial.uncovered_vertices.empty());
  auto e = evaluate_map_on_meshes(p.part, p.whole, pairs_of(*forward), &p.part_to_whole);
  ASSERT_TRUE(e) << e.error().message;
  EXPECT_LT(e->frac_err_above_0_1, 0.1) << "D_grd " << e->D_grd;
  // A right map moves the part's small patches rigidly (local_rigidity.h); the rigid twin
  // (Matcher::run) ran, and whichever map was kept, it is the right one (checked above).
  EXPECT_LT(forward->local_rigidity, kRigidPart);
  EXPECT_NE(forward->partial.rigid_twin, "not run");
  EXPECT_FALSE(std::isnan(forward->partial.other_rigidity));
  // Its matches deep in the part are counted, and a right map leaves no hole beside them
  // (partiality.h, interior_gaps).
  EXPECT_GT(forward->partial.interior_matches, 0u);
  EXPECT_LT(forward->partial.gap_matches, ConfidenceFeatures::kHoleWitnesses);

  // The whole onto the part: the same match, run from the part, reported source -> target.
  auto backward = match_meshes(p.whole, p.part, options());
  ASSERT_TRUE(backward) << backward.error().message;
  EXPECT_EQ(backward->partial.part, "target");
  ASSERT_EQ(backward->matches.size(), forward->matches.size());
  for (std::size_t i = 0; i < forward->matches.size(); ++i) {
    EXPECT_EQ(backward->matches[i].source_vertex, forward->matches[i].target_vertex);
    EXPECT_EQ(backward->matches[i].target_vertex, forward->matches[i].source_vertex);
  }
  EXPECT_EQ(backward->source_shape.report.n_vertices, p.whole.n_vertices());
  EXPECT_EQ(backward->target_shape.report.n_vertices, p.part.n_vertices());
  EXPECT_EQ(backward->source_extremities, forward->target_extremities);
  EXPECT_EQ(backward->local_rigidity, forward->local_rigidity);  // measured from the part, either way
  auto b = evaluate_map_on_meshes(p.whole, p.part, pairs_of(*backward), &p.whole_to_part);
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_LT(b->frac_err_above_0_1, 0.1);

  // Partial matching off: the complete-pair pipeline, as before.
  MatchOptions off = options();
  off.partial = PartialMode::kOff;
  auto plain = match_meshes(p.whole, p.part, off);
  ASSERT_TRUE(plain) << plain.error().message;
  EXPECT_EQ(plain->partial.part, "none");
  EXPECT_NE(plain->distance_scale, "units");
}

TEST(PartialMatching, APartIsMatchedAgainByItsRigidTwinWhichReplacesItOnlyWhenBothMeasuresAgree) {
  // A cut to 45% of the extent along z onto another pose. Every part runs the rigid twin; its
  // map replaces the first only when it fits the whole's surface better and is more nearly
  // rigid, so a kept twin is the more rigid of the two (the other's rigidity is reported).
  const TriangleMesh posed = make_creature({.subdivisions = 4, .pose = 0.0});
  const TriangleMesh whole = make_creature({.subdivisions = 4, .pose = 0.6});
  const auto cut = testing::cut_mesh(posed, 2, 0.45);
  for (std::uint64_t seed = 1; seed <= 2; ++seed) {
    MatchOptions o = options();
    o.seed = seed;
    auto r = match_meshes(cut.part, whole, o);
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_TRUE(r->partial.rigid_twin == "first kept" || r->partial.rigid_twin == "twin kept") << r->partial.rigid_twin;
    ASSERT_FALSE(std::isnan(r->partial.other_rigidity));
    if (r->partial.rigid_twin == "twin kept") {
      EXPECT_LT(r->local_rigidity, r->partial.other_rigidity);
    }
    // The same seed, the same result.
    auto again = match_meshes(cut.part, whole, o);
    ASSERT_TRUE(again);
    EXPECT_EQ(pairs_of(*again).target, pairs_of(*r).target);
  }
}

TEST(PartialMatching, TheRigidTwinsSecondRunIsOnTheFirstRunsWhole) {
  // A cut to half the extent along x (53% of the area, so the first run keeps the whole's N
  // samples); the twin runs, as on every part. Both second runs need the whole at the part's
  // spacing; it is prepared once (counted through the caller's preparer) and the result is the
  // default preparer's.
  const TriangleMesh posed = make_creature({.subdivisions = 4, .pose = 0.0});
  const TriangleMesh whole = make_creature({.subdivisions = 4, .pose = 0.6});
  const auto cut = testing::cut_mesh(posed, 0, 0.5);
  MatchOptions o = options();
  o.seed = 1;
  auto pair = prepare_pair(cut.part, whole, o);
  ASSERT_TRUE(pair) << pair.error().message;
  CountingSetup counting;
  auto matcher = Matcher::create(pair->first, pair->second, o, counting.setup);
  ASSERT_TRUE(matcher) << matcher.error().message;
  ASSERT_GE(matcher->space().partiality().area_ratio, kResampleAbove);
  auto result = matcher->run();
  ASSERT_TRUE(result) << result.error().message;
  ASSERT_NE(result->partial.rigid_twin, "not run");
  EXPECT_EQ(counting.calls.load(), 1);
  EXPECT_EQ(counting.asked.load(), whole_samples_at_part_spacing(matcher->space().partiality(), o.samples));
  auto plain = match_prepared(pair->first, pair->second, o);
  ASSERT_TRUE(plain) << plain.error().message;
  EXPECT_EQ(plain->partial.rigid_twin, result->partial.rigid_twin);
  EXPECT_EQ(pairs_of(*plain).target, pairs_of(*result).target);
  // A second run() of the same matcher prepares the whole again (run() lets it go) and gives
  // the same result.
  auto again = matcher->run();
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(counting.calls.load(), 2);
  EXPECT_EQ(pairs_of(*again).target, pairs_of(*result).target);
}

TEST(PartialMatching, ADenseMapOfAWholeOntoItsPartIsRefusedUpFront) {
  const PartAndWhole p = part_and_whole();
  auto pair = prepare_pair(p.whole, p.part, testing::preparation(30, GeodesicMethod::kHybrid));
  ASSERT_TRUE(pair) << pair.error().message;
  auto matcher = Matcher::create(pair->first, pair->second, options(30));
  ASSERT_TRUE(matcher) << matcher.error().message;
  EXPECT_TRUE(matcher->swapped());
  const Status s = matcher->dense_supported();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("swap"), std::string::npos);
  auto forward = Matcher::create(pair->second, pair->first, options(30));
  ASSERT_TRUE(forward) << forward.error().message;
  EXPECT_FALSE(forward->swapped());
  EXPECT_TRUE(forward->dense_supported());
}

TEST(PartialMatching, APartsTwoRunsSideBySideGiveTheOneThreadResult) {
  // With more than one thread a part's second run goes on a thread of its own (Matcher::run);
  // the result must be the one of a single thread, match for match, and repeat exactly.
  const PartAndWhole p = part_and_whole();
  MatchOptions one = options(), two = options();
  one.threads = 1;
  two.threads = 2;
  auto pair = prepare_pair(p.part, p.whole, two);
  ASSERT_TRUE(pair) << pair.error().message;
  auto a = match_prepared(pair->first, pair->second, one);
  auto b = match_prepared(pair->first, pair->second, two);
  auto c = match_prepared(pair->first, pair->second, two);
  ASSERT_TRUE(a && b && c);
  ASSERT_EQ(b->partial.part, "source");
  EXPECT_FALSE(std::isnan(b->partial.runs_agreement));  // both runs were made
  EXPECT_EQ(pairs_of(*a).target, pairs_of(*b).target);
  EXPECT_EQ(pairs_of(*b).target, pairs_of(*c).target);
  EXPECT_EQ(a->d_iso, b->d_iso);
  EXPECT_EQ(a->partial.runs_agreement, b->partial.runs_agreement);
  EXPECT_EQ(a->confidence.probability, b->confidence.probability);
}

TEST(PartialMatching, APartsSecondWholeIsPreparedWhenTheMatchRuns) {
  // The second run's whole (sampled at the part's spacing) is prepared by run(), beside the
  // first run, through the caller's preparer; create() prepares nothing for a part this large.
  const PartAndWhole p = part_and_whole();
  MatchOptions o = options(30);
  o.geodesics = GeodesicMethod::kDijkstra;
  auto pair = prepare_pair(p.part, p.whole, o);
  ASSERT_TRUE(pair) << pair.error().message;
  CountingSetup counting;
  auto matcher = Matcher::create(pair->first, pair->second, o, counting.setup);
  ASSERT_TRUE(matcher) << matcher.error().message;
  ASSERT_EQ(matcher->space().partiality().part, PartSide::kSource);
  EXPECT_EQ(counting.calls.load(), 0);
  auto result = matcher->run();
  ASSERT_TRUE(result) << result.error().message;
  EXPECT_EQ(counting.calls.load(), 1);
  EXPECT_EQ(counting.asked.load(), whole_samples_at_part_spacing(matcher->space().partiality(), 30));
  EXPECT_FALSE(std::isnan(result->partial.runs_agreement));  // both runs were made
  // The default preparer gives the same match.
  auto plain = match_prepared(pair->first, pair->second, o);
  ASSERT_TRUE(plain) << plain.error().message;
  EXPECT_EQ(pairs_of(*plain).target, pairs_of(*result).target);

  // A stop request reaches the second run's preparation: the run stops.
  CancelToken cancel;
  cancel.cancel();
  counting.setup.cancel = &cancel;
  auto stopping = Matcher::create(pair->first, pair->second, o, counting.setup);
  ASSERT_TRUE(stopping) << stopping.error().message;
  auto stopped = stopping->run(nullptr, &cancel);
  ASSERT_FALSE(stopped);
  EXPECT_EQ(stopped.error().code, ErrorCode::kCancelled);
}

TEST(PartialMatching, ASmallPartsWholeIsSampledAtThePartsSpacingBeyondFourTimesN) {
  // A creature's end cut off at two fifths of its extent, about a tenth of its area: its whole is
  // prepared again with N / area ratio samples, more than 4 N (with 4 N a part under a quarter
  // of the whole finds too few of the whole's samples in its region: docs/algorithm.md, Partial
  // shapes), and the part's map is right.
  const TriangleMesh posed = make_creature({.subdivisions = 4, .pose = 0.0});
  const TriangleMesh whole = make_creature({.subdivisions = 4, .pose = 0.6});
  const auto cut = testing::cut_mesh(posed, 1, 0.4);
  GroundTruth truth;
  truth.target_of_source.assign(cut.old_of_new.begin(), cut.old_of_new.end());
  const MatchOptions o = options(60);
  auto pair = prepare_pair(cut.part, whole, o);
  ASSERT_TRUE(pair) << pair.error().message;
  CountingSetup counting;
  auto matcher = Matcher::create(pair->first, pair->second, o, counting.setup);
  ASSERT_TRUE(matcher) << matcher.error().message;
  const Partiality& partiality = matcher->space().partiality();
  ASSERT_EQ(partiality.part, PartSide::kSource);
  ASSERT_LT(partiality.area_ratio, 0.2);
  ASSERT_GT(partiality.area_ratio, kPartAreaMin);
  auto result = matcher->run();
  ASSERT_TRUE(result) << result.error().message;
  // Under a fifth of the whole (asserted above): more than 5 N samples.
  EXPECT_EQ(counting.asked.load(), static_cast<std::size_t>(std::round(60 / partiality.area_ratio)));
  auto e = evaluate_map_on_meshes(cut.part, whole, pairs_of(*result), &truth);
  ASSERT_TRUE(e) << e.error().message;
  EXPECT_LT(e->frac_err_above_0_1, 0.1) << "D_grd " << e->D_grd << ", area ratio " << partiality.area_ratio;
}

TEST(PartialMatching, APartsLandmarksAreTheFullMatchsExtremities) {
  // Landmarks of a part come from the full match (phi alone is wrong on most parts): the same
  // matches as a full match of the pair, cut down to the part's extremities.
  const PartAndWhole p = part_and_whole();
  // Restarts asked on every pair: a full match would run three; the landmarks' runs one.
  MatchOptions asked = options();
  asked.restarts = 3;
  asked.restart_always = true;
  MatchOptions marks = asked;
  marks.landmarks_only = true;
  marks.adaptive = false;  // as the CLI and the service ask for landmarks
  auto pair = prepare_pair(p.part, p.whole, marks);
  ASSERT_TRUE(pair) << pair.error().message;
  auto landmarks = match_prepared(pair->first, pair->second, marks);
  ASSERT_TRUE(landmarks) << landmarks.error().message;
  EXPECT_EQ(landmarks->partial.part, "source");
  EXPECT_TRUE(landmarks->adaptive);
  ASSERT_EQ(landmarks->matches.size(), landmarks->source_extremities);
  auto full = match_meshes(p.part, p.whole, asked);
  ASSERT_TRUE(full) << full.error().message;
  // (A kept rigid twin reports no restarts: its runs start from the rigid hypotheses.)
  EXPECT_TRUE(full->restarts.size() == 3u || full->partial.rigid_twin == "twin kept");
  EXPECT_LE(landmarks->restarts.size(), 1u);

  // The full match landmarks take theirs from: one start, one cycle (kPartLandmarkRestarts,
  // kPartLandmarkCycles), whatever the options ask of a full match.
  MatchOptions fast = asked;
  fast.restarts = kPartLandmarkRestarts;
  fast.adaptive_cycles = kPartLandmarkCycles;
  auto whole_map = match_meshes(p.part, p.whole, fast);
  ASSERT_TRUE(whole_map) << whole_map.error().message;
  for (const Match& m : landmarks->matches) {
    ASSERT_LT(m.sample, whole_map->matches.size());
    EXPECT_EQ(m.source_vertex, whole_map->matches[m.sample].source_vertex);
    EXPECT_EQ(m.target_vertex, whole_map->matches[m.sample].target_vertex);
  }
  EXPECT_EQ(landmarks->d_iso, whole_map->d_iso);
  EXPECT_EQ(landmarks->confidence.probability, whole_map->confidence.probability);
  auto e = evaluate_map_on_meshes(p.part, p.whole, pairs_of(*landmarks), &p.part_to_whole);
  ASSERT_TRUE(e) << e.error().message;
  EXPECT_EQ(e->frac_err_above_0_1, 0.0) << "D_grd " << e->D_grd;
}

TEST(PartialMatching, APartsMatchAboveTheMemoryLimitIsRefusedBeforeItIsPrepared) {
  // A limit checked on vertex counts alone prices a part's landmarks as landmarks; they come from
  // a full match of two runs (and a part's full match runs twice). The matcher, which finds the
  // part, checks its own estimate: above the limit kResourceExhausted with the sizes, and no
  // shape is prepared again (not even a small part's whole for its first run); at the limit the
  // match runs. A complete pair is not checked here.
  const PartAndWhole p = part_and_whole();
  MatchOptions marks = options();
  marks.landmarks_only = true;
  marks.adaptive = false;
  auto pair = prepare_pair(p.part, p.whole, marks);
  ASSERT_TRUE(pair) << pair.error().message;
  const std::size_t vertex_counts_say = estimate_match_bytes(p.part.n_vertices(), p.whole.n_vertices(), marks);
  const std::size_t m = whole_samples_at_part_spacing(
      detect_partiality(surface_openness(pair->first.mesh, pair->first.graph),
                        surface_openness(pair->second.mesh, pair->second.graph), PartialMode::kAuto),
      marks.samples);
  const std::size_t part_needs = estimate_part_match_bytes(p.part.n_vertices(), p.whole.n_vertices(), m, marks);
  ASSERT_GT(part_needs, vertex_counts_say);
  std::atomic<int> prepared{0};
  MatcherSetup setup;
  setup.prepare = [&](const PreparedShape& shape, const MatchOptions& with,
                      const CancelToken*) -> Result<std::shared_ptr<const PreparedShape>> {
    ++prepared;
    auto again = prepare_for_match(shape.full_mesh(), with, nullptr);
    if (!again) return again.error();
    return std::make_shared<const PreparedShape>(std::move(*again));
  };
  setup.max_bytes = vertex_counts_say;
  auto refused = Matcher::create(pair->first, pair->second, marks, setup);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::kResourceExhausted);
  EXPECT_NE(refused.error().message.find("landmarks of a part"), std::string::npos) << refused.error().message;
  EXPECT_NE(refused.error().message.find(std::to_string(p.whole.n_vertices())), std::string::npos);
  EXPECT_EQ(prepared.load(), 0);
  setup.max_bytes = part_needs;
  auto allowed = Matcher::create(pair->first, pair->second, marks, setup);
  ASSERT_TRUE(allowed) << allowed.error().message;
  auto landmarks = allowed->run();
  ASSERT_TRUE(landmarks) << landmarks.error().message;
  EXPECT_EQ(landmarks->partial.part, "source");

  // The full match of the part is checked alike; a complete pair under the same tight limit is not.
  auto full_pair = prepare_pair(p.part, p.whole, options());
  ASSERT_TRUE(full_pair) << full_pair.error().message;
  MatcherSetup tight;
  tight.max_bytes = estimate_match_bytes(p.part.n_vertices(), p.whole.n_vertices(), options());
  auto full_refused = Matcher::create(full_pair->first, full_pair->second, options(), tight);
  ASSERT_FALSE(full_refused);
  EXPECT_EQ(full_refused.error().code, ErrorCode::kResourceExhausted);
  EXPECT_NE(full_refused.error().message.find("the part's match"), std::string::npos) << full_refused.error().message;
  // A small part's first run prepares its whole again too: refused before that.
  const auto small = testing::cut_mesh(make_creature({.subdivisions = 4, .pose = 0.0}), 1, 0.45);
  auto small_pair = prepare_pair(small.part, p.whole, options());
  ASSERT_TRUE(small_pair) << small_pair.error().message;
  MatcherSetup counted = setup;
  counted.max_bytes = estimate_match_bytes(small.part.n_vertices(), p.whole.n_vertices(), options());
  prepared = 0;
  auto small_refused = Matcher::create(small_pair->first, small_pair->second, options(), counted);
  ASSERT_FALSE(small_refused);
  EXPECT_EQ(small_refused.error().code, ErrorCode::kResourceExhausted);
  EXPECT_EQ(prepared.load(), 0);
  auto whole_pair = prepare_pair(p.whole, p.whole, options());
  ASSERT_TRUE(whole_pair) << whole_pair.error().message;
  tight.max_bytes = 1;
  EXPECT_TRUE(Matcher::create(whole_pair->first, whole_pair->second, options(), tight));
}

TEST(PartialMatching, ALargePartsLandmarksComeFromTheFullMatchAtFullResolution) {
  // Landmarks of meshes above kLandmarkCoarseAbove vertices are prepared on coarse copies; when
  // one shape is a part, its landmarks still come from the full match, run on the meshes as
  // given (here a whole of 40K vertices).
  PartAndWhole p;
  const TriangleMesh posed = make_creature({.subdivisions = 6, .pose = 0.0});
  p.whole = make_creature({.subdivisions = 6, .pose = 0.6});
  const auto cut = testing::cut_mesh(posed, 1, 0.8);
  p.part = cut.part;
  ASSERT_GT(p.whole.n_vertices(), kLandmarkCoarseAbove);
  MatchOptions marks = options(40);
  marks.landmarks_only = true;
  marks.adaptive = false;
  auto pair = prepare_pair(p.part, p.whole, marks);
  ASSERT_TRUE(pair) << pair.error().message;
  ASSERT_FALSE(pair->second.original_vertex.empty());  // the whole on a coarse copy
  ASSERT_TRUE(pair->second.given_mesh);
  EXPECT_LT(pair->second.mesh.n_vertices(), p.whole.n_vertices());
  EXPECT_EQ(pair->second.full_mesh().n_vertices(), p.whole.n_vertices());
  auto landmarks = match_prepared(pair->first, pair->second, marks);
  ASSERT_TRUE(landmarks) << landmarks.error().message;
  EXPECT_EQ(landmarks->partial.part, "source");
  EXPECT_TRUE(landmarks->adaptive);
  ASSERT_EQ(landmarks->matches.size(), landmarks->source_extremities);

  MatchOptions fast = options(40);  // the full match landmarks run: one start, one cycle
  fast.restarts = kPartLandmarkRestarts;
  fast.adaptive_cycles = kPartLandmarkCycles;
  auto whole_map = match_meshes(p.part, p.whole, fast);
  ASSERT_TRUE(whole_map) << whole_map.error().message;
  for (const Match& m : landmarks->matches) {
    ASSERT_LT(m.sample, whole_map->matches.size());
    EXPECT_EQ(m.source_vertex, whole_map->matches[m.sample].source_vertex);
    EXPECT_EQ(m.target_vertex, whole_map->matches[m.sample].target_vertex);
  }
  EXPECT_EQ(landmarks->confidence.probability, whole_map->confidence.probability);
}

TEST(PartialMatching, RestartsRunFromTheFinalistsAndTheBestIsKept) {
  // A torus and a shuffled copy: several distinct, equally good maps make every choice ambiguous.
  const TriangleMesh a = torus(1.0, 0.4, 48, 24);
  const TriangleMesh b = permute_vertices(a, 5).mesh;
  MatchOptions o = options(30);
  o.selection.finalist_ratio = 100;
  o.selection.ambiguity_threshold = 100;
  o.adaptive_cycles = 1;
  auto r = match_meshes(a, b, o);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->restarts.size(), 3u);
  double lowest = 1e9;
  for (const RestartRun& run : r->restarts) lowest = std::min(lowest, run.objective);
  EXPECT_EQ(r->restarts[r->kept_restart].objective, lowest);
  EXPECT_EQ(r->restarts[r->kept_restart].agreement, 1.0);
  EXPECT_EQ(r->chosen_alternative, r->restarts[r->kept_restart].alternative);
  // Each restart has its own seed, and the whole is deterministic.
  EXPECT_NE(r->restarts[0].ga_seed, r->restarts[1].ga_seed);
  auto again = match_meshes(a, b, o);
  ASSERT_TRUE(again);
  ASSERT_EQ(again->matches.size(), r->matches.size());
  for (std::size_t i = 0; i < r->matches.size(); ++i) EXPECT_EQ(again->matches[i].target_vertex, r->matches[i].target_vertex);
  // One start only: a single run, and the ambiguity is reported as such.
  o.restarts = 1;
  auto single = match_meshes(a, b, o);
  ASSERT_TRUE(single);
  EXPECT_EQ(single->restarts.size(), 1u);
  EXPECT_LE(single->confidence.score, 0.5);
  bool named = false;
  for (const auto& reason : single->confidence.reasons) named |= reason.find("no restarts settled it") != std::string::npos;
  EXPECT_TRUE(named);
}

}  // namespace
}  // namespace isocorr
