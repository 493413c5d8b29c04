#include "event_lines.h"

#include <cstdio>

namespace isocorr::cli {
namespace {

using nlohmann::json;

const char* phase_name(v1::Phase p) {
  switch (p) {
    case v1::PHASE_LOADING: return "loading";
    case v1::PHASE_GEODESICS: return "geodesics";
    case v1::PHASE_INITIAL_BIJECTION: return "initial_bijection";
    case v1::PHASE_GENETIC_ALGORITHM: return "genetic_algorithm";
    case v1::PHASE_ADAPTIVE_SAMPLING: return "adaptive_sampling";
    default: return "unspecified";
  }
}

}  // namespace

const char* state_text(v1::JobState s) {
  switch (s) {
    case v1::JOB_STATE_QUEUED: return "queued";
    case v1::JOB_STATE_RUNNING: return "running";
    case v1::JOB_STATE_SUCCEEDED: return "succeeded";
    case v1::JOB_STATE_FAILED: return "failed";
    case v1::JOB_STATE_CANCELLED: return "cancelled";
    default: return "unknown";
  }
}

namespace {

json known(double x) { return x < 0 ? json(nullptr) : json(x); }  // the protocol's -1: unknown

}  // namespace

json event_line(const v1::JobEvent& e) {
  json j = {{"job_id", e.job_id()}, {"sequence", e.sequence()}, {"time_unix", e.time_unix()}};
  switch (e.event_case()) {
    case v1::JobEvent::kSnapshot:
      j["event"] = "snapshot";
      j["state"] = state_text(e.snapshot().state());
      if (e.snapshot().state() == v1::JOB_STATE_QUEUED) j["position"] = e.snapshot().queue_position();
      break;
    case v1::JobEvent::kQueued:
      j["event"] = "queued";
      j["position"] = e.queued().position();
      break;
    case v1::JobEvent::kPhaseStarted:
      j["event"] = "phase_started";
      j["phase"] = phase_name(e.phase_started().phase());
      break;
    case v1::JobEvent::kPhaseFinished:
      j["event"] = "phase_finished";
      j["phase"] = phase_name(e.phase_finished().phase());
      j["seconds"] = e.phase_finished().seconds();
      j["cached"] = e.phase_finished().cached();
      break;
    case v1::JobEvent::kGeneration:
      j["event"] = "generation";
      j["phase"] = phase_name(e.generation().phase());
      j["generation"] = e.generation().generation();
      j["best_fitness"] = e.generation().best_fitness();
      j["best_d_iso"] = e.generation().best_d_iso();
      j["mean_fitness"] = e.generation().mean_fitness();
      j["elapsed_seconds"] = e.generation().elapsed_seconds();
      break;
    case v1::JobEvent::kAdaptiveIteration:
      j["event"] = "adaptive_sweep";
      j["phase"] = "adaptive_sampling";
      j["sweep"] = e.adaptive_iteration().iteration();
      j["moved"] = e.adaptive_iteration().moved();
      j["energy"] = e.adaptive_iteration().energy();
      j["d_iso"] = e.adaptive_iteration().d_iso();
      j["elapsed_seconds"] = e.adaptive_iteration().elapsed_seconds();
      break;
    case v1::JobEvent::kBijectionChosen:
      j["event"] = "bijection_chosen";
      j["extremity_matches"] = e.bijection_chosen().extremity_matches();
      j["alternatives"] = e.bijection_chosen().alternatives();
      j["chosen"] = e.bijection_chosen().chosen();
      j["orientation"] = known(e.bijection_chosen().orientation());
      j["runner_up_gap"] = known(e.bijection_chosen().runner_up_gap());
      j["ambiguous"] = e.bijection_chosen().ambiguous();
      break;
    case v1::JobEvent::kFinished:
      j["event"] = "finished";
      j["state"] = state_text(e.finished().state());
      break;
    default: j["event"] = "unknown"; break;
  }
  return j;
}

json result_line(const v1::Job& job) {
  json j = {{"event", "result"}, {"job_id", job.job_id()}, {"state", state_text(job.state())}};
  if (job.state() == v1::JOB_STATE_SUCCEEDED) {
    const v1::JobResult& r = job.result();
    j["D_iso"] = r.d_iso();
    j["seed"] = r.seed();
    j["samples"] = r.samples();
    j["generations"] = r.generations();
    j["matches"] = r.matches_size();
    j["warnings"] = json(std::vector<std::string>(r.warnings().begin(), r.warnings().end()));
    j["seconds"] = r.times().total();
  } else {
    j["error"] = {{"code", job.error().code()}, {"message", job.error().message()}};
  }
  return j;
}

void print_line(const json& line) {
  const std::string text = line.dump();
  std::fwrite(text.data(), 1, text.size(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

}  // namespace isocorr::cli
