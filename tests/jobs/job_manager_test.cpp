// The job layer on its own, without any transport: submission, quotas, the event log and its
// compaction, cancellation, shutdown, and workers that wait for start().
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "isocorr/mesh/mesh_io.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "isocorr/jobs/job_manager.h"
#include "isocorr/jobs/sqlite_job_store.h"
#include "isocorr/jobs/mesh_store.h"
#include "isocorr/jobs/shape_cache.h"
#include "isocorr/matching/correspondence.h"
#include "isocorr/matching/partiality.h"
#include "test_pairs.h"

namespace isocorr::jobs {
namespace {

using namespace std::chrono_literals;

JobSpec creature_spec(double pose, std::uint64_t seed = 3) {
  JobSpec spec;
  for (auto* side : {&spec.source, &spec.target}) {
    side->kind = ShapeInput::Kind::kInlineMesh;
    side->inline_format = MeshFormat::kOff;
  }
  spec.source.inline_bytes = mesh_to_off_text(make_creature({.subdivisions = 2}));
  spec.target.inline_bytes = mesh_to_off_text(make_creature({.subdivisions = 2, .pose = pose}));
  spec.options.samples = 20;
  spec.options.seed = seed;
  spec.options.threads = 1;
  spec.options.ga.max_generations = 60;
  return spec;
}

struct Fixture {
  MeshStore meshes{{}, {.max_bytes = 8 << 20, .max_vertices = 100000, .max_faces = 200000}};
  ShapeCache cache{64 << 20};
  std::unique_ptr<JobStore> store = [] {
    auto opened = SqliteJobStore::open({});
    return std::move(opened.value());
  }();
  static JobManagerOptions options(bool start, std::size_t per_client = 64) {
    JobManagerOptions o;
    o.workers = 1;
    o.start_workers = start;
    o.max_jobs_per_client = per_client;
    return o;
  }
};

// Waits for the job's end; its events as seen by one watcher from the start.
std::vector<JobEvent> follow(JobWatch& watch) {
  std::vector<JobEvent> all;
  std::uint64_t next = 1;
  for (int i = 0; i < 3000; ++i) {
    std::vector<JobEvent> batch;
    const bool more = wait_events(watch.record(), next, batch, std::chrono::steady_clock::now() + 100ms);
    for (auto& e : batch) {
      next = e.sequence + 1;
      all.push_back(std::move(e));
    }
    if (!more) break;
  }
  return all;
}

// Submits `spec`, waits (up to a minute) for its end and expects it to have succeeded.
Result<JobSnapshot> run_to_end(JobManager& jobs, const JobSpec& spec) {
  auto job = jobs.submit(spec);
  EXPECT_TRUE(job) << job.error().message;
  if (!job) return job;
  for (int i = 0; i < 6000 && !is_finished(jobs.get(job->id)->state); ++i) std::this_thread::sleep_for(10ms);
  auto done = jobs.get(job->id);
  EXPECT_EQ(done->state, JobState::kSucceeded) << (done->error ? done->error->message : "");
  return done;
}

TEST(JobManager, AJobRunsToItsResultAndAWatcherSeesEveryEventInOrder) {
  Fixture f;
  JobManager jobs(f.meshes, f.cache, *f.store, Fixture::options(true));
  std::unique_ptr<JobWatch> watch;
  auto job = jobs.submit(creature_spec(0.5), "", "", &watch);
  ASSERT_TRUE(job) << job.error().message;
  EXPECT_EQ(job->state, JobState::kQueued);
  EXPECT_EQ(job->id.rfind(jobs.server_id() + "-", 0), 0u);
  EXPECT_EQ(job->source_description.rfind("sha256:", 0), 0u) << "inline meshes are stored and named by hash";
  ASSERT_TRUE(watch);
  const auto events = follow(*watch);
  ASSERT_GE(events.size(), 5u);
  EXPECT_TRUE(std::holds_alternative<QueuedEvent>(events.front().body));
  ASSERT_TRUE(events.back().is_finished());
  for (std::size_t i = 0; i < events.size(); ++i) EXPECT_EQ(events[i].sequence, i + 1) << "a watcher misses nothing";
  const JobSnapshot& done = std::get<FinishedEvent>(events.back().body).job;
  ASSERT_EQ(done.state, JobState::kSucceeded) << (done.error ? done.error->message : "");
  ASSERT_TRUE(done.result);
  EXPECT_EQ(done.result->matches.size(), 20u);
  EXPECT_EQ(done.result->seed, 3u);
  auto got = jobs.get(job->id);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->state, JobState::kSucceeded);
  EXPECT_FALSE(jobs.get(job->id, "someone else")) << "another client's job is unknown";
}

TEST(JobManager, AFinishedJobNobodyWatchesKeepsACompactedLog) {
  Fixture f;
  JobManager jobs(f.meshes, f.cache, *f.store, Fixture::options(true));
  auto job = jobs.submit(creature_spec(0.4));
  ASSERT_TRUE(job);
  for (int i = 0; i < 600 && !is_finished(jobs.get(job->id)->state); ++i) std::this_thread::sleep_for(10ms);
  auto watch = jobs.watch(job->id);
  ASSERT_TRUE(watch);
  std::vector<JobEvent> log;
  EXPECT_FALSE(wait_events((*watch)->record(), 1, log, std::chrono::steady_clock::now()));
  ASSERT_TRUE(log.back().is_finished());
  for (std::size_t i = 1; i < log.size(); ++i) {
    const bool progress = std::holds_alternative<GenerationEvent>(log[i].body) ||
                          std::holds_alternative<AdaptiveSamplingStats>(log[i].body);
    EXPECT_FALSE(progress && log[i].body.index() == log[i - 1].body.index()) << "one progress event per run";
    EXPECT_GT(log[i].sequence, log[i - 1].sequence);
  }
  EXPECT_LT(log.size(), 30u);
}

TEST(JobManager, QuotasQueueingAndStartAreEnforced) {
  Fixture f;
  JobManager jobs(f.meshes, f.cache, *f.store, Fixture::options(false, 1));
  auto first = jobs.submit(creature_spec(0.3), "", "client-a");
  ASSERT_TRUE(first);
  auto second = jobs.submit(creature_spec(0.3), "", "client-a");
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().code, ErrorCode::kResourceExhausted);
  EXPECT_TRUE(jobs.submit(creature_spec(0.3), "", "client-b")) << "another client has its own room";
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(jobs.get(first->id)->state, JobState::kQueued) << "no worker runs before start()";
  EXPECT_EQ(jobs.queued(), 2u);
  auto cancelled = jobs.cancel(first->id);
  ASSERT_TRUE(cancelled);
  EXPECT_EQ(cancelled->state, JobState::kCancelled);
  EXPECT_TRUE(jobs.submit(creature_spec(0.3), "", "client-a")) << "a cancelled job frees its client's room";
  jobs.start();
  EXPECT_EQ(jobs.workers(), 1u);
  jobs.shutdown(0ms);
  auto late = jobs.submit(creature_spec(0.3), "", "client-c");
  ASSERT_FALSE(late);
  EXPECT_EQ(late.error().code, ErrorCode::kUnavailable) << "the code a client retries elsewhere";
}

TEST(JobManager, AHugeDeadlineSaturatesInsteadOfCancellingTheJob) {
  Fixture f;
  JobManager jobs(f.meshes, f.cache, *f.store, Fixture::options(true));
  JobSpec spec = creature_spec(0.3);
  spec.deadline_seconds = 1e300;  // nanoseconds of this overflow any integer clock
  auto job = jobs.submit(spec);
  ASSERT_TRUE(job) << job.error().message;
  for (int i = 0; i < 600 && !is_finished(jobs.get(job->id)->state); ++i) std::this_thread::sleep_for(10ms);
  const auto done = jobs.get(job->id);
  EXPECT_EQ(done->state, JobState::kSucceeded) << (done->error ? done->error->message : "");
}

TEST(JobManager, ABadSideIsRefusedNamingIt) {
  Fixture f;
  JobManager jobs(f.meshes, f.cache, *f.store, Fixture::options(false));
  JobSpec spec = creature_spec(0.2);
  spec.target.kind = ShapeInput::Kind::kMeshId;
  spec.target.mesh_id = "sha256:0000";
  auto r = jobs.submit(spec);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kNotFound);
  EXPECT_NE(r.error().message.find("target"), std::string::npos) << r.error().message;
  JobSpec matrix = creature_spec(0.2);
  matrix.source.kind = ShapeInput::Kind::kGeodesics;
  matrix.source.geodesics = {{0, 1, 2}, {0, 1, 1, 1, 0, 1, 1, 1, 0}, 0};
  auto m = jobs.submit(matrix);
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("source geodesic matrix has 3 samples"), std::string::npos) << m.error().message;
}

// A small part onto its whole: the whole, sampled again at the part's spacing, goes through the
// shape cache like any prepared shape, so that a second job on the same pair prepares nothing.
TEST(JobManager, ASmallPartsResampledWholeIsCachedForTheNextJob) {
  Fixture f;
  JobManager jobs(f.meshes, f.cache, *f.store, Fixture::options(true));
  JobSpec spec = creature_spec(0.3);
  const auto cut = isocorr::testing::cut_mesh(make_creature({.subdivisions = 4}), 1, 0.45);
  spec.source.inline_bytes = mesh_to_off_text(cut.part);
  spec.target.inline_bytes = mesh_to_off_text(make_creature({.subdivisions = 4, .pose = 0.3}));
  spec.options.samples = 30;
  spec.options.geodesics = GeodesicMethod::kDijkstra;
  const auto first = run_to_end(jobs, spec);
  ASSERT_TRUE(first && first->result);
  ASSERT_EQ(first->result->partial.part, "source");
  ASSERT_LT(first->result->partial.area_ratio, kResampleAbove);
  const CacheStats after_first = f.cache.stats();
  EXPECT_EQ(after_first.entries, 3u) << "the part, the whole at N and the whole at the part's spacing";
  const auto second = run_to_end(jobs, spec);
  ASSERT_TRUE(second && second->result);
  const CacheStats after_second = f.cache.stats();
  EXPECT_EQ(after_second.entries, 3u);
  EXPECT_EQ(after_second.misses, after_first.misses) << "the second job prepares nothing";
  EXPECT_GT(after_second.hits, after_first.hits);
  ASSERT_EQ(second->result->matches.size(), first->result->matches.size());
  for (std::size_t i = 0; i < first->result->matches.size(); ++i) {
    EXPECT_EQ(second->result->matches[i].target_vertex, first->result->matches[i].target_vertex);
  }
}

// A part's landmarks job prepares its shapes again as a full match does, cached under that
// preparation's key: a full job on the same pair afterwards prepares nothing more and, asked for
// the landmarks' one start and one cycle, gives the map the landmarks were taken from.
TEST(JobManager, APartsLandmarksJobSharesTheFullMatchsPreparation) {
  Fixture f;
  JobManager jobs(f.meshes, f.cache, *f.store, Fixture::options(true));
  JobSpec spec = creature_spec(0.3);
  const auto cut = isocorr::testing::cut_mesh(make_creature({.subdivisions = 4}), 1, 0.8);
  spec.source.inline_bytes = mesh_to_off_text(cut.part);
  spec.target.inline_bytes = mesh_to_off_text(make_creature({.subdivisions = 4, .pose = 0.3}));
  spec.options.samples = 30;
  JobSpec marks = spec;
  marks.options.landmarks_only = true;
  marks.options.adaptive = false;
  const auto landmarks = run_to_end(jobs, marks);
  ASSERT_TRUE(landmarks && landmarks->result);
  ASSERT_EQ(landmarks->result->partial.part, "source");
  EXPECT_TRUE(landmarks->result->adaptive) << "taken from the full match";
  ASSERT_EQ(landmarks->result->matches.size(), landmarks->result->source_extremities);
  const CacheStats after_landmarks = f.cache.stats();
  // The full match the landmarks came from: one start and one cycle (match_options.h).
  spec.options.restarts = isocorr::kPartLandmarkRestarts;
  spec.options.adaptive_cycles = isocorr::kPartLandmarkCycles;
  const auto full = run_to_end(jobs, spec);
  ASSERT_TRUE(full && full->result);
  EXPECT_EQ(f.cache.stats().misses, after_landmarks.misses) << "the full job prepares nothing more";
  for (const Match& m : landmarks->result->matches) {
    ASSERT_LT(m.sample, full->result->matches.size());
    EXPECT_EQ(m.target_vertex, full->result->matches[m.sample].target_vertex);
  }
}

// A limit checked on the vertex counts at submission prices a part's landmarks as landmarks; the
// job that turns out to hold a part is checked again by the matcher, fails with the sizes in its
// message, and the next job runs.
TEST(JobManager, APartsLandmarksJobAboveTheMemoryLimitFailsAndTheNextJobRuns) {
  Fixture f;
  JobSpec marks = creature_spec(0.3);
  const auto cut = isocorr::testing::cut_mesh(make_creature({.subdivisions = 4}), 1, 0.8);
  const TriangleMesh whole = make_creature({.subdivisions = 4, .pose = 0.3});
  marks.source.inline_bytes = mesh_to_off_text(cut.part);
  marks.target.inline_bytes = mesh_to_off_text(whole);
  marks.options.samples = 30;
  marks.options.landmarks_only = true;
  marks.options.adaptive = false;
  JobManagerOptions o = Fixture::options(true);
  o.max_job_bytes = estimate_match_bytes(cut.part.n_vertices(), whole.n_vertices(), marks.options);
  ASSERT_LT(o.max_job_bytes, estimate_part_match_bytes(cut.part.n_vertices(), whole.n_vertices(),
                                                       marks.options.samples, marks.options));
  JobManager jobs(f.meshes, f.cache, *f.store, o);
  auto job = jobs.submit(marks);
  ASSERT_TRUE(job) << job.error().message;
  for (int i = 0; i < 6000 && !is_finished(jobs.get(job->id)->state); ++i) std::this_thread::sleep_for(10ms);
  const auto failed = jobs.get(job->id);
  ASSERT_EQ(failed->state, JobState::kFailed);
  ASSERT_TRUE(failed->error);
  EXPECT_EQ(failed->error->code, ErrorCode::kResourceExhausted);
  EXPECT_NE(failed->error->message.find("landmarks of a part"), std::string::npos) << failed->error->message;
  const auto next = run_to_end(jobs, creature_spec(0.3));
  ASSERT_TRUE(next && next->result);
}

}  // namespace
}  // namespace isocorr::jobs
