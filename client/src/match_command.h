// `isocorr match`: its parsed arguments and what its in-process run and its --server run
// (remote_match.cpp, in isocorr-remote only) share.
#pragma once

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "isocorr/evaluation/evaluation.h"
#include "isocorr/matching/matcher.h"
#include "isocorr/util/status.h"

namespace isocorr::cli {

struct MatchArgs {
  std::string source, target, pairs_path, json_path, gt_path, dense_path, geodesics = "hybrid", as_stages = "none",
              scale = "area", partial = "auto";
  bool gt_identity = false, no_adaptive = false, quiet = false, drop_outliers = false, landmarks = false;
  bool no_coarse_target = false;
  bool events = false;  // --server only: JSON lines on stdout instead of the summary
  MatchOptions options;
};

// The flags given by name or as switches (--geodesics, --scale, --partial, --as-stages,
// --no-adaptive, --landmarks, --drop-outliers: kDropOutliersFactor unless --outlier-factor
// says) written into a.options, the one way from flags to MatchOptions of in-process runs,
// `match --server` and `submit`. Ranges are validate_options'. kInvalidArgument naming the flag.
Status apply_match_flags(MatchArgs& a);

// The ground truth --gt or --gt-identity asks for (nullopt: none), checked against the meshes'
// vertex counts. Fails with kInvalidArgument / kNotFound / kIo as read_ground_truth does.
Result<std::optional<GroundTruth>> ground_truth_for(const MatchArgs& a, std::size_t n_source, std::size_t n_target);

// Writes a dense map (`image[v]`: target vertex of source vertex v, -1 unreached) to --dense as a
// pairs file and says so on `say` (null: silent). Fails with kIo when the file cannot be written.
Status write_dense(const MatchArgs& a, const MatchResult& result, const std::vector<std::int64_t>& image,
                   double seconds, std::FILE* say);

// Runs a parsed `match --server ...`: the job on the server the top-level options of `app` name,
// then the same outputs as in-process. Returns the exit code.
int run_remote_match(MatchArgs& a, CLI::App& app);

}  // namespace isocorr::cli
