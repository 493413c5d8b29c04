// The result schema's conversion: every field of JobResult is written by to_proto (a field added
// to the proto without its conversion fails here), and from_proto gives the result back whole.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "isocorr/result_conversion.h"
#include "isocorr/evaluation/result_json.h"

namespace isocorr {
namespace {

namespace pb = ::google::protobuf;

// A result with every field away from its default.
MatchResult every_field_set() {
  MatchResult r;
  r.matches = {{0, 10, 20, 0.01, false}, {1, 11, 21, 0.5, true}};
  r.ga_target_samples = {3, 4};
  r.d_iso = 0.02;
  r.ga_d_iso = 0.03;
  r.paper_ga_d_iso = 0.04;
  r.initial_bijection = {{10, 20}, {11, 21}};
  r.initial_bijection_d_iso = 0.05;
  r.initial_generations = 7;
  r.source_extremities = 6;
  r.target_extremities = 5;
  r.initial_alternatives = 9;
  r.chosen_alternative = 2;
  r.orientation_used = true;
  r.ambiguous_symmetry = true;
  r.runner_up_gap = 0.015;
  r.screened_because_ambiguous = true;
  ScreenedAlternative a;
  a.alternative = 2;
  a.refined_d_iso = 0.06;
  a.weighted_d_iso = 0.07;
  a.screened_d_iso = 0.08;
  a.orientation = 0.9;
  a.area_mismatch = 0.1;
  a.chosen = true;
  a.target_vertices = {20, 21};
  ScreenedAlternative unscreened;  // NaN stays unknown
  unscreened.alternative = 5;
  unscreened.refined_d_iso = 0.07;
  unscreened.weighted_d_iso = 0.08;
  r.alternatives = {a, unscreened};
  r.orientation_score = 0.97;
  r.warnings = {"a warning"};
  r.generations = 123;
  r.ga_stop = "stalled";
  r.ga_fitness = 0.96;
  r.adaptive = true;
  r.adaptive_sweeps = 12;
  r.adaptive_moves = 200;
  r.candidate_rounds = 3;
  r.candidate_moves = 40;
  r.coarse_target_vertices = 13226;
  r.local_rigidity = 0.12;
  r.surface_fit = 0.07;
  r.distance_scale = "area";
  r.distance_scale_ratio = 1.04;
  r.geodesics = "hybrid";
  for (MatchedShape* s : {&r.source_shape, &r.target_shape}) {
    s->report = {.n_vertices = 100, .n_faces = 196, .n_components = 2, .largest_component_size = 98,
                 .unreferenced_vertices = 1, .boundary_edges = 6, .nonmanifold_edges = 1, .zero_area_faces = 3,
                 .warnings = {"mesh has holes"}};
    s->diameter = 1.5;
  }
  r.target_shape.diameter = 1.6;
  r.seed = 42;
  r.samples = 2;
  r.outlier_factor = 3;
  r.outliers = 1;
  r.partial = {.mode = "auto", .part = "source", .source_openness = 3.5, .target_openness = 0.1,
               .area_ratio = 0.6, .reason = "the source is open", .uncovered_vertices = {7, 9},
               .uncovered_share = 0.02, .interior_matches = 40, .gap_matches = 2, .runs_agreement = 0.75,
               .rigid_twin = "twin kept", .other_rigidity = 0.31, .replaced_matches = 7};
  r.restarts = {{.alternative = 2, .ga_seed = 11, .objective = 0.2, .d_iso = 0.02, .agreement = 1.0},
                {.alternative = 5, .ga_seed = 12, .objective = 0.21, .d_iso = 0.03, .agreement = 0.3}};
  r.kept_restart = 1;
  r.objective = 0.2;
  r.confidence = {.reliable = true, .score = 0.7, .probability = 0.8, .reasons = {"a reason"}};
  r.times = {.loading = 0.1, .geodesics = 0.2, .initial_bijection = 0.3, .genetic_algorithm = 0.4,
             .adaptive_sampling = 0.5, .total = 1.5};
  return r;
}

// Names of the fields of `m` (recursively, "a.b") left at their defaults.
void unset_fields(const pb::Message& m, const std::string& prefix, std::vector<std::string>& out) {
  const pb::Descriptor* d = m.GetDescriptor();
  const pb::Reflection* reflection = m.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    const std::string name = prefix + f->name();
    if (f->is_repeated()) {
      if (reflection->FieldSize(m, f) == 0) out.push_back(name);
      if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
        for (int k = 0; k < reflection->FieldSize(m, f); ++k) {
          unset_fields(reflection->GetRepeatedMessage(m, f, k), name + "[" + std::to_string(k) + "].", out);
        }
      }
      continue;
    }
    if (!reflection->HasField(m, f)) {
      out.push_back(name);
      continue;
    }
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) unset_fields(reflection->GetMessage(m, f), name + ".", out);
  }
}

TEST(ResultConversion, ToProtoWritesEveryField) {
  const v1::JobResult proto = to_proto(every_field_set());
  std::vector<std::string> unset;
  unset_fields(proto, "", unset);
  // Left at their defaults on purpose: a false flag (matches[0] is no outlier; finalists[1] not
  // chosen, not screened: no map), the Match fields phi's pairs do not use, and the one field
  // the server sets itself (geodesics_cached).
  const std::vector<std::string> expected = {
      "matches[0].outlier",   "initial_bijection[0].d_iso", "initial_bijection[0].outlier",
      "initial_bijection[1].d_iso", "initial_bijection[1].outlier", "times.geodesics_cached",
      "finalists[1].chosen",  "finalists[1].target_vertices", "dense_target_vertices"};
  EXPECT_EQ(unset, expected);
}

TEST(ResultConversion, FromProtoGivesTheResultBack) {
  const MatchResult original = every_field_set();
  const MatchResult back = from_proto(to_proto(original));
  EXPECT_EQ(to_json(back), to_json(original)) << nlohmann::json::diff(to_json(original), to_json(back)).dump(1);
  EXPECT_TRUE(std::isnan(back.alternatives[1].screened_d_iso));
}

TEST(ResultConversion, UnknownsOfAnOlderDaemonAreDerivedOrLeftUnknown) {
  v1::JobResult old;
  old.set_orientation_score(0.9);
  old.set_adaptive_sweeps(4);
  const MatchResult r = from_proto(old);
  EXPECT_TRUE(r.orientation_used);
  EXPECT_TRUE(r.adaptive);
  EXPECT_TRUE(std::isinf(r.runner_up_gap));
  EXPECT_EQ(r.distance_scale, "diameter");
  EXPECT_DOUBLE_EQ(r.distance_scale_ratio, 1.0);
  EXPECT_TRUE(std::isnan(r.local_rigidity));  // not a perfectly rigid map
  EXPECT_TRUE(std::isnan(r.surface_fit));     // nor a perfect fit
}

}  // namespace
}  // namespace isocorr
