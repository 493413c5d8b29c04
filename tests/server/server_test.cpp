// Integration tests: the real isocorrd binary on port 0, talked to over real gRPC.
#include <gtest/gtest.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>
#include <thread>

#include "isocorr/matching/correspondence.h"
#include "isocorr/evaluation/evaluation.h"
#include "isocorr/mesh/mesh_io.h"
#include "isocorr/mesh/procedural_shapes.h"
#include "daemon_process.h"
#include "isocorr/mesh_id.h"
#include "isocorr/v1/correspondence.grpc.pb.h"

namespace isocorr {
namespace {

namespace fs = std::filesystem;
namespace v1 = ::isocorr::v1;
using namespace std::chrono_literals;
using testing::Daemon;
using testing::creature_job;
using testing::off_bytes;

// grpc.health.v1.Health/Check for `service` by a generic call (no generated health stubs):
// 1 SERVING, 2 NOT_SERVING, -1 the call failed with `failed` set.
int health_of(const std::shared_ptr<grpc::Channel>& channel, const std::string& service,
              grpc::StatusCode* failed = nullptr) {
  grpc::GenericStub generic(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 5s);
  std::string request;  // HealthCheckRequest { string service = 1; }
  if (!service.empty()) request = std::string("\x0a") + static_cast<char>(service.size()) + service;
  grpc::Slice slice(request);
  grpc::ByteBuffer in(&slice, 1), out;
  std::promise<grpc::Status> done;
  generic.UnaryCall(&ctx, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &in, &out,
                    [&done](grpc::Status s) { done.set_value(std::move(s)); });
  const grpc::Status status = done.get_future().get();
  if (!status.ok()) {
    if (failed) *failed = status.error_code();
    return -1;
  }
  std::vector<grpc::Slice> slices;
  (void)out.Dump(&slices);
  std::string bytes;
  for (const auto& sl : slices) bytes.append(reinterpret_cast<const char*>(sl.begin()), sl.size());
  return bytes.size() >= 2 && bytes[0] == 0x08 ? bytes[1] : 0;
}

std::vector<v1::JobEvent> watch_all(v1::Correspondence::Stub& stub, const std::string& id, grpc::Status* status) {
  grpc::ClientContext ctx;
  v1::WatchJobRequest req;
  req.set_job_id(id);
  auto reader = stub.WatchJob(&ctx, req);
  std::vector<v1::JobEvent> events;
  v1::JobEvent e;
  while (reader->Read(&e)) events.push_back(e);
  *status = reader->Finish();
  return events;
}

TEST(Server, JobStreamsProgressInOrderAndMatchesTheInProcessResult) {
  Daemon d;
  auto stub = d.stub();
  const auto request = creature_job(3, 0.7, 40);
  grpc::ClientContext ctx;
  auto reader = stub->SubmitAndWatch(&ctx, request);
  std::vector<v1::JobEvent> events;
  v1::JobEvent e;
  while (reader->Read(&e)) events.push_back(e);
  ASSERT_TRUE(reader->Finish().ok());
  ASSERT_GE(events.size(), 8u);
  EXPECT_TRUE(events.front().has_snapshot());
  EXPECT_TRUE(events.back().has_finished());
  std::uint32_t last_generation = 0;
  bool saw_queued = false, saw_chosen = false, saw_as = false;
  for (std::size_t i = 1; i < events.size(); ++i) {
    EXPECT_EQ(events[i].sequence(), i) << "events arrive in order, none missing";
    if (events[i].has_queued()) saw_queued = true;
    if (events[i].has_bijection_chosen()) saw_chosen = true;
    if (events[i].has_adaptive_iteration()) saw_as = true;
    if (events[i].has_generation() && events[i].generation().phase() == v1::PHASE_GENETIC_ALGORITHM) {
      EXPECT_EQ(events[i].generation().generation(), last_generation + 1);
      last_generation = events[i].generation().generation();
    }
  }
  EXPECT_TRUE(saw_queued && saw_chosen && saw_as);
  const v1::Job& job = events.back().finished();
  ASSERT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.error().message();
  EXPECT_EQ(job.result().generations(), last_generation);

  // The same job in-process gives the same matches.
  MatchOptions options;
  options.samples = 40;
  options.seed = 7;
  // From the same bytes the daemon parsed (OFF text: float precision, as `isocorr match` reads it).
  auto source = read_mesh_from_memory(request.source().inline_mesh().data(), MeshFormat::kOff);
  auto target = read_mesh_from_memory(request.target().inline_mesh().data(), MeshFormat::kOff);
  ASSERT_TRUE(source && target);
  auto local = match_meshes(*source, *target, options);
  ASSERT_TRUE(local);
  ASSERT_EQ(job.result().matches_size(), static_cast<int>(local->matches.size()));
  for (std::size_t i = 0; i < local->matches.size(); ++i) {
    EXPECT_EQ(job.result().matches(static_cast<int>(i)).source_vertex(), local->matches[i].source_vertex);
    EXPECT_EQ(job.result().matches(static_cast<int>(i)).target_vertex(), local->matches[i].target_vertex);
  }
  EXPECT_DOUBLE_EQ(job.result().d_iso(), local->d_iso);
  EXPECT_EQ(job.result().seed(), 7u);
  // How sure the choice of phi was travels too.
  EXPECT_EQ(job.result().chosen_alternative(), local->chosen_alternative);
  EXPECT_EQ(job.result().alternatives_scored(), local->initial_alternatives);
  EXPECT_GT(job.result().alternatives_scored(), 0u);
  EXPECT_DOUBLE_EQ(job.result().initial_bijection_d_iso(), local->initial_bijection_d_iso);
  ASSERT_TRUE(job.result().has_runner_up_gap());
  EXPECT_DOUBLE_EQ(job.result().runner_up_gap(), std::isinf(local->runner_up_gap) ? -1.0 : local->runner_up_gap);
  EXPECT_EQ(job.result().screened_because_ambiguous(), local->screened_because_ambiguous);
  EXPECT_EQ(job.result().outlier_factor(), 0.0);

  // Get returns the result; a late watcher gets the snapshot and the log, compacted now that the
  // job finished and nobody watches: every event but the per-generation and per-sweep ones,
  // of which the last of each run stays.
  grpc::ClientContext gctx;
  v1::GetJobRequest get;
  get.set_job_id(job.job_id());
  v1::Job got;
  ASSERT_TRUE(stub->GetJob(&gctx, get, &got).ok());
  EXPECT_EQ(got.result().matches_size(), 40);
  grpc::Status st;
  const auto replay = watch_all(*stub, job.job_id(), &st);
  EXPECT_TRUE(st.ok());
  std::vector<std::uint64_t> expected, replayed;
  const auto progress = [](const v1::JobEvent& x) { return x.has_generation() || x.has_adaptive_iteration(); };
  for (std::size_t i = 1; i < events.size(); ++i) {
    const bool last_of_run = i + 1 == events.size() || events[i + 1].event_case() != events[i].event_case();
    if (!progress(events[i]) || last_of_run) expected.push_back(events[i].sequence());
  }
  for (std::size_t i = 1; i < replay.size(); ++i) replayed.push_back(replay[i].sequence());
  EXPECT_EQ(replayed, expected);
  EXPECT_LT(replay.size(), events.size() / 2) << "the log is bounded";
  EXPECT_EQ(replay.front().snapshot().state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_TRUE(replay.back().has_finished());
}

TEST(Server, SixteenClientsAtOnceAreAllAnsweredAndSecondJobsSkipGeodesics) {
  Daemon d;
  std::vector<std::future<v1::Job>> clients;
  for (int c = 0; c < 16; ++c) {
    clients.push_back(std::async(std::launch::async, [&d, c] {
      auto stub = d.stub();
      grpc::ClientContext ctx;
      auto reader = stub->SubmitAndWatch(&ctx, creature_job(2, 0.5, 20, 100 + c));
      v1::JobEvent e, last;
      while (reader->Read(&e)) last = e;
      const grpc::Status status = reader->Finish();
      EXPECT_TRUE(status.ok()) << "client " << c << ": " << status.error_code() << " " << status.error_message();
      return last.finished();
    }));
  }
  std::size_t cached = 0;
  for (auto& f : clients) {
    const v1::Job job = f.get();
    EXPECT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.error().message();
    cached += job.result().times().geodesics_cached() ? 1 : 0;
  }
  // Every job uses the same two meshes: all but the first few (run concurrently) hit the cache.
  EXPECT_GE(cached, 12u);
}

TEST(Server, CancelMidGaEndsPromptlyAndFreesTheWorker) {
  Daemon d({"--workers", "1"});
  auto stub = d.stub();
  auto big = creature_job(4, 0.8, 150);
  big.mutable_options()->set_max_generations(100000);
  grpc::ClientContext ctx;
  v1::Job submitted;
  ASSERT_TRUE(stub->SubmitJob(&ctx, big, &submitted).ok());
  // Wait for the GA to start, then cancel.
  grpc::ClientContext wctx;
  v1::WatchJobRequest w;
  w.set_job_id(submitted.job_id());
  auto reader = stub->WatchJob(&wctx, w);
  v1::JobEvent e;
  while (reader->Read(&e)) {
    if (e.has_generation() && e.generation().phase() == v1::PHASE_GENETIC_ALGORITHM) break;
  }
  const auto t0 = std::chrono::steady_clock::now();
  grpc::ClientContext cctx;
  v1::CancelJobRequest cancel;
  cancel.set_job_id(submitted.job_id());
  v1::Job after;
  ASSERT_TRUE(stub->CancelJob(&cctx, cancel, &after).ok());
  v1::JobEvent last;
  while (reader->Read(&e)) last = e;
  reader->Finish();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);
  ASSERT_TRUE(last.has_finished());
  EXPECT_EQ(last.finished().state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(last.finished().error().code(), static_cast<int>(grpc::StatusCode::CANCELLED));
  // The single worker is free again.
  grpc::ClientContext sctx;
  auto small = stub->SubmitAndWatch(&sctx, creature_job(2, 0.3, 20));
  while (small->Read(&e)) last = e;
  EXPECT_TRUE(small->Finish().ok());
  EXPECT_EQ(last.finished().state(), v1::JOB_STATE_SUCCEEDED);
}

TEST(Server, HealthAnswersForTheServiceByNameAndDrainingRefusesJobsAsUnavailable) {
  Daemon d({"--workers", "1"});
  ASSERT_TRUE(d.started());
  EXPECT_EQ(health_of(d.channel(), ""), 1);
  EXPECT_EQ(health_of(d.channel(), "isocorr.v1.Correspondence"), 1);
  grpc::StatusCode unknown_code = grpc::StatusCode::OK;
  EXPECT_EQ(health_of(d.channel(), "no.such.Service", &unknown_code), -1);
  EXPECT_EQ(unknown_code, grpc::StatusCode::NOT_FOUND);
  // A job long enough to keep the daemon draining for a while after SIGTERM.
  auto stub = d.stub();
  auto long_job = creature_job(4, 0.7, 150);
  long_job.mutable_options()->set_max_generations(1000);
  {
    grpc::ClientContext ctx;
    v1::Job job;
    ASSERT_TRUE(stub->SubmitJob(&ctx, long_job, &job).ok());
  }
  std::this_thread::sleep_for(300ms);
  d.begin_stop();
  std::this_thread::sleep_for(150ms);
  grpc::ClientContext ctx;
  v1::Job refused;
  const grpc::Status s = stub->SubmitJob(&ctx, creature_job(2, 0.5, 20), &refused);
  // Refused by the draining daemon, or (had the job ended) by a daemon already gone: either way
  // the code a client with several servers retries elsewhere.
  EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAVAILABLE) << s.error_message();
  grpc::StatusCode failed = grpc::StatusCode::OK;
  const int draining = health_of(d.channel(), "isocorr.v1.Correspondence", &failed);
  EXPECT_TRUE(draining == 2 || (draining == -1 && failed == grpc::StatusCode::UNAVAILABLE))
      << draining << " " << failed;
}

// SIGTERM while a watched job runs: the job finishes within the grace period and its watcher
// gets every event up to the final one, never UNAVAILABLE instead; 20 times over, since it is a race.
TEST(Server, WatchersOfAJobFinishingDuringShutdownGetItsFinalEvent) {
  int lost = 0;
  for (int run = 0; run < 20; ++run) {
    Daemon d({"--workers", "1"});
    ASSERT_TRUE(d.started());
    auto stub = d.stub();
    grpc::ClientContext ctx;
    auto reader = stub->SubmitAndWatch(&ctx, creature_job(3, 0.6, 30, static_cast<std::uint64_t>(run + 1)));
    std::vector<v1::JobEvent> events;
    v1::JobEvent e;
    bool signalled = false;
    while (reader->Read(&e)) {
      events.push_back(e);
      // Stop the daemon at different points of the job from run to run.
      const bool at = run % 2 == 0 ? e.has_generation() : e.has_bijection_chosen();
      if (!signalled && at) {
        d.begin_stop();
        signalled = true;
      }
    }
    const grpc::Status status = reader->Finish();
    const bool got_final = status.ok() && !events.empty() && events.back().has_finished();
    if (!got_final) ++lost;
    EXPECT_TRUE(got_final) << "run " << run << ": " << status.error_code() << " " << status.error_message();
    if (got_final) {
      EXPECT_EQ(events.back().finished().state(), v1::JOB_STATE_SUCCEEDED);
    }
    EXPECT_TRUE(signalled) << "run " << run;
    EXPECT_EQ(d.stop(), 0);
  }
  EXPECT_EQ(lost, 0);
}

TEST(Server, QueueFullIsResourceExhausted) {
  Daemon d({"--workers", "1", "--queue-size", "2"});
  auto stub = d.stub();
  auto slow = creature_job(4, 0.8, 150);
  slow.mutable_options()->set_max_generations(100000);
  grpc::StatusCode last = grpc::StatusCode::OK;
  std::vector<std::string> ids;
  for (int i = 0; i < 6 && last == grpc::StatusCode::OK; ++i) {
    grpc::ClientContext ctx;
    v1::Job job;
    last = stub->SubmitJob(&ctx, slow, &job).error_code();
    if (last == grpc::StatusCode::OK) ids.push_back(job.job_id());
  }
  EXPECT_EQ(last, grpc::StatusCode::RESOURCE_EXHAUSTED);
  for (const auto& id : ids) {
    grpc::ClientContext ctx;
    v1::CancelJobRequest c;
    c.set_job_id(id);
    v1::Job j;
    EXPECT_TRUE(stub->CancelJob(&ctx, c, &j).ok());
  }
}

// Submits `r` and follows its events to the end; the job as it finished.
v1::Job run_to_end(v1::Correspondence::Stub& stub, const v1::SubmitJobRequest& r) {
  grpc::ClientContext ctx;
  auto reader = stub.SubmitAndWatch(&ctx, r);
  v1::JobEvent e, last;
  while (reader->Read(&e)) last = e;
  EXPECT_TRUE(reader->Finish().ok());
  return last.finished();
}

// Submits as `token`'s client ("" without a token).
grpc::Status submit_as(v1::Correspondence::Stub& stub, const std::string& token, const v1::SubmitJobRequest& r,
                       v1::Job* job) {
  grpc::ClientContext ctx;
  if (!token.empty()) ctx.AddMetadata("authorization", "Bearer " + token);
  return stub.SubmitJob(&ctx, r, job);
}

grpc::Status cancel_as(v1::Correspondence::Stub& stub, const std::string& token, const std::string& id) {
  grpc::ClientContext ctx;
  if (!token.empty()) ctx.AddMetadata("authorization", "Bearer " + token);
  v1::CancelJobRequest c;
  c.set_job_id(id);
  v1::Job j;
  return stub.CancelJob(&ctx, c, &j);
}

TEST(Server, PerClientJobLimitStopsOneClientAndNotTheOthers) {
  const fs::path tokens = fs::temp_directory_path() / ("isocorr_limit_tokens_" + std::to_string(::getpid()));
  std::ofstream(tokens) << "alice alice-token-0123456789\nbob bob-token-abcdefghijkl\n";
  Daemon d({"--workers", "1", "--max-jobs-per-client", "2", "--tokens", tokens.string()});
  auto stub = d.stub();
  const std::string alice = "alice-token-0123456789", bob = "bob-token-abcdefghijkl";
  auto slow = creature_job(4, 0.8, 150);
  slow.mutable_options()->set_max_generations(100000);
  std::vector<std::string> ids;
  for (int i = 0; i < 2; ++i) {
    v1::Job job;
    ASSERT_TRUE(submit_as(*stub, alice, slow, &job).ok());
    ids.push_back(job.job_id());
  }
  v1::Job job;
  const grpc::Status third = submit_as(*stub, alice, slow, &job);
  EXPECT_EQ(third.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(third.error_message().find("per-client limit"), std::string::npos) << third.error_message();
  // Bob is not held up by Alice's jobs.
  ASSERT_TRUE(submit_as(*stub, bob, creature_job(2, 0.3, 20), &job).ok());
  EXPECT_TRUE(cancel_as(*stub, bob, job.job_id()).ok());
  // A finished (here: cancelled) job frees its place.
  EXPECT_TRUE(cancel_as(*stub, alice, ids[1]).ok());
  ASSERT_TRUE(submit_as(*stub, alice, slow, &job).ok()) << "the cancelled job no longer counts";
  ids[1] = job.job_id();
  for (const auto& id : ids) EXPECT_TRUE(cancel_as(*stub, alice, id).ok());
  fs::remove(tokens);
}

TEST(Server, JobsAboveTheMemoryLimitAreRefusedBeforeTheyRun) {
  const fs::path data = fs::temp_directory_path() / ("isocorr_memory_limit_" + std::to_string(::getpid()));
  fs::remove_all(data);
  // N = 1000 on a 2562-vertex creature: about 130 MiB, mostly the GA's 10 N permutations.
  auto big = creature_job(4, 0.5, 1000);
  std::string source_id, target_id;
  {
    // The same meshes stored by a small job (cancelled: only the stored meshes matter).
    Daemon d({"--workers", "1"}, data);
    auto stub = d.stub();
    auto small = big;
    small.mutable_options()->set_samples(20);
    v1::Job job;
    ASSERT_TRUE(submit_as(*stub, "", small, &job).ok());
    source_id = job.source_description();
    target_id = job.target_description();
    EXPECT_TRUE(cancel_as(*stub, "", job.job_id()).ok());
  }
  v1::SubmitJobRequest by_id;
  by_id.mutable_source()->set_mesh_id(source_id);
  by_id.mutable_target()->set_mesh_id(target_id);
  *by_id.mutable_options() = big.options();
  {
    // Sizes known at submission (an inline mesh is parsed then): refused at once.
    Daemon d({"--max-job-memory-mb", "64"}, data);
    auto stub = d.stub();
    v1::Job job;
    const grpc::Status refused = submit_as(*stub, "", big, &job);
    EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_NE(refused.error_message().find("per-job limit of 64 MiB"), std::string::npos) << refused.error_message();
  }
  {
    // Stored meshes not parsed since a restart: sizes unknown at submission, so the job is
    // accepted, and fails before preparing anything.
    Daemon d({"--max-job-memory-mb", "64"}, data);
    auto stub = d.stub();
    grpc::ClientContext ctx;
    auto reader = stub->SubmitAndWatch(&ctx, by_id);
    v1::JobEvent e, last;
    while (reader->Read(&e)) last = e;
    EXPECT_TRUE(reader->Finish().ok());
    ASSERT_TRUE(last.has_finished());
    EXPECT_EQ(last.finished().state(), v1::JOB_STATE_FAILED);
    EXPECT_EQ(last.finished().error().code(), static_cast<int>(grpc::StatusCode::RESOURCE_EXHAUSTED));
    EXPECT_NE(last.finished().error().message().find("per-job limit"), std::string::npos)
        << last.finished().error().message();
    // Small jobs still run.
    grpc::ClientContext sctx;
    auto small = stub->SubmitAndWatch(&sctx, creature_job(2, 0.3, 20));
    while (small->Read(&e)) last = e;
    EXPECT_TRUE(small->Finish().ok());
    EXPECT_EQ(last.finished().state(), v1::JOB_STATE_SUCCEEDED) << last.finished().error().message();
  }
  fs::remove_all(data);
}

TEST(Server, DeadlinesEndJobsAsDeadlineExceededAndPrioritiesOrderTheQueue) {
  Daemon d({"--workers", "1"});
  auto stub = d.stub();
  // A job that cannot finish in 0.3 s.
  auto slow = creature_job(4, 0.8, 150);
  slow.mutable_options()->set_max_generations(100000);
  slow.mutable_options()->set_deadline_seconds(0.3);
  grpc::ClientContext c1;
  v1::Job first;
  ASSERT_TRUE(stub->SubmitJob(&c1, slow, &first).ok());
  // While it runs, queue a low- and a high-priority job: the high one runs first.
  auto low = creature_job(2, 0.3, 20);
  low.mutable_options()->set_priority(0);
  auto high = creature_job(2, 0.3, 20, 8);
  high.mutable_options()->set_priority(5);
  v1::Job low_job, high_job;
  grpc::ClientContext c2, c3;
  ASSERT_TRUE(stub->SubmitJob(&c2, low, &low_job).ok());
  ASSERT_TRUE(stub->SubmitJob(&c3, high, &high_job).ok());
  EXPECT_EQ(high_job.queue_position(), 0u);  // ahead of the low one
  grpc::Status st;
  const auto slow_events = watch_all(*stub, first.job_id(), &st);
  ASSERT_TRUE(st.ok());
  const v1::Job& ended = slow_events.back().finished();
  EXPECT_EQ(ended.state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(ended.error().code(), static_cast<int>(grpc::StatusCode::DEADLINE_EXCEEDED)) << ended.error().message();
  const auto low_events = watch_all(*stub, low_job.job_id(), &st);
  const auto high_events = watch_all(*stub, high_job.job_id(), &st);
  ASSERT_EQ(low_events.back().finished().state(), v1::JOB_STATE_SUCCEEDED);
  ASSERT_EQ(high_events.back().finished().state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_LT(high_events.back().finished().started_unix(), low_events.back().finished().started_unix());
}

TEST(Server, GeodesicMatricesGiveTheSameMatchesAsTheMeshes) {
  Daemon d;
  auto stub = d.stub();
  // Sample sets exactly as the daemon prepares the meshes.
  auto a = prepare_shape(make_creature({.subdivisions = 3}), 30);
  auto b = prepare_shape(make_creature({.subdivisions = 3, .pose = 0.6}), 30);
  ASSERT_TRUE(a && b);
  auto with_meshes = creature_job(3, 0.6, 30, 11);
  with_meshes.mutable_options()->set_adaptive_sampling(false);
  v1::SubmitJobRequest with_matrices = with_meshes;
  const PreparedShape* shapes[2] = {&*a, &*b};
  v1::ShapeInput* sides[2] = {with_matrices.mutable_source(), with_matrices.mutable_target()};
  for (int k = 0; k < 2; ++k) {
    auto* m = sides[k]->mutable_geodesics();
    for (std::uint32_t v : shapes[k]->samples.vertices()) m->add_sample_vertices(v);
    for (std::size_t i = 0; i < 30; ++i) {
      for (std::size_t j = 0; j < 30; ++j) m->add_distances(static_cast<float>(shapes[k]->samples.distance(i, j) * shapes[k]->diameter));
    }
    m->set_diameter(shapes[k]->diameter);
  }
  v1::Job results[2];
  const v1::SubmitJobRequest* requests[2] = {&with_meshes, &with_matrices};
  for (int k = 0; k < 2; ++k) {
    grpc::ClientContext ctx;
    auto reader = stub->SubmitAndWatch(&ctx, *requests[k]);
    v1::JobEvent e;
    while (reader->Read(&e)) {
      if (e.has_finished()) results[k] = e.finished();
    }
    ASSERT_TRUE(reader->Finish().ok());
    ASSERT_EQ(results[k].state(), v1::JOB_STATE_SUCCEEDED) << results[k].error().message();
  }
  ASSERT_EQ(results[0].result().matches_size(), results[1].result().matches_size());
  std::size_t same = 0;
  for (int i = 0; i < results[0].result().matches_size(); ++i) {
    same += results[0].result().matches(i).target_vertex() == results[1].result().matches(i).target_vertex();
  }
  // Matrices lose the orientation and area cues (no meshes), so a few matches may differ;
  // both maps must still be right (the creatures share vertex ids: identity ground truth).
  EXPECT_GE(same, 24u);
  const TriangleMesh ma = make_creature({.subdivisions = 3}), mb = make_creature({.subdivisions = 3, .pose = 0.6});
  const GroundTruth gt = identity_ground_truth(ma.n_vertices());
  double d_grd[2];
  for (int k = 0; k < 2; ++k) {
    VertexPairs pairs;
    for (const auto& m : results[k].result().matches()) {
      pairs.source.push_back(m.source_vertex());
      pairs.target.push_back(m.target_vertex());
    }
    auto ev = evaluate_map_on_meshes(ma, mb, pairs, &gt, 2);
    ASSERT_TRUE(ev) << ev.error().message;
    d_grd[k] = ev->D_grd;
  }
  // 30 samples on 642 vertices: the best map onto the target samples has D_grd 0.054.
  EXPECT_LT(d_grd[0], 0.06);
  EXPECT_LT(d_grd[1], d_grd[0] + 0.02);
}

TEST(Server, BadRequestsAreInvalidArgumentAndTheDaemonKeepsServing) {
  Daemon d;
  auto stub = d.stub();
  auto bad = creature_job(2, 0.5, 20);
  bad.mutable_source()->mutable_inline_mesh()->set_data("OFF\n1000000000 1 0\n0 0 0\n");
  grpc::ClientContext c1;
  v1::Job job;
  auto st = stub->SubmitJob(&c1, bad, &job);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("source"), std::string::npos) << st.error_message();

  auto no_target = creature_job(2, 0.5, 20);
  no_target.clear_target();
  grpc::ClientContext c2;
  EXPECT_EQ(stub->SubmitJob(&c2, no_target, &job).error_code(), grpc::StatusCode::INVALID_ARGUMENT);

  auto unknown = creature_job(2, 0.5, 20);
  unknown.mutable_target()->set_mesh_id("sha256:0000");
  grpc::ClientContext c3;
  EXPECT_EQ(stub->SubmitJob(&c3, unknown, &job).error_code(), grpc::StatusCode::NOT_FOUND);

  auto too_many = creature_job(2, 0.5, 20);
  too_many.mutable_options()->set_samples(100000);
  grpc::ClientContext c4;
  EXPECT_EQ(stub->SubmitJob(&c4, too_many, &job).error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);

  grpc::ClientContext c5;
  v1::GetJobRequest g;
  g.set_job_id("no-such-job");
  EXPECT_EQ(stub->GetJob(&c5, g, &job).error_code(), grpc::StatusCode::NOT_FOUND);

  // An upload that stops half-way.
  grpc::ClientContext c6;
  v1::MeshRef ref;
  auto writer = stub->UploadMesh(&c6, &ref);
  v1::UploadMeshRequest part;
  part.mutable_header()->set_format(v1::MESH_FORMAT_OFF);
  part.mutable_header()->set_size_bytes(1000);
  writer->Write(part);
  part.set_chunk("OFF\n3 1 0\n");
  writer->Write(part);
  writer->WritesDone();
  EXPECT_EQ(writer->Finish().error_code(), grpc::StatusCode::INVALID_ARGUMENT);

  // Still serving.
  grpc::ClientContext c7;
  auto reader = stub->SubmitAndWatch(&c7, creature_job(2, 0.5, 20));
  v1::JobEvent e, last;
  while (reader->Read(&e)) last = e;
  EXPECT_TRUE(reader->Finish().ok());
  EXPECT_EQ(last.finished().state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_TRUE(d.alive());
}

TEST(Server, TheRegressionCorpusIsRefusedAndTheDaemonKeepsServing) {
  Daemon d;
  auto stub = d.stub();
  std::size_t refused = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(ISOCORR_REGRESSIONS) / "meshes")) {
    std::ifstream in(entry.path(), std::ios::binary);
    std::stringstream bytes;
    bytes << in.rdbuf();
    const std::string ext = entry.path().extension().string();
    auto r = creature_job(2, 0.5, 20);
    r.mutable_target()->mutable_inline_mesh()->set_data(bytes.str());
    r.mutable_target()->mutable_inline_mesh()->set_format(ext == ".ply"   ? v1::MESH_FORMAT_PLY
                                                          : ext == ".obj" ? v1::MESH_FORMAT_OBJ
                                                          : ext == ".stl" ? v1::MESH_FORMAT_STL
                                                                          : v1::MESH_FORMAT_OFF);
    grpc::ClientContext ctx;
    v1::Job job;
    const auto st = stub->SubmitJob(&ctx, r, &job);
    EXPECT_TRUE(st.error_code() == grpc::StatusCode::INVALID_ARGUMENT ||
                st.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED)
        << entry.path().filename() << ": " << st.error_code() << " " << st.error_message();
    EXPECT_NE(st.error_message().find("target"), std::string::npos) << st.error_message();
    refused += st.ok() ? 0 : 1;
  }
  EXPECT_GE(refused, 30u);
  // Broken geodesic matrices: wrong size, asymmetric, negative, NaN.
  const auto matrix_job = [](std::vector<float> distances, std::vector<std::uint32_t> ids) {
    v1::SubmitJobRequest r;
    for (auto* side : {r.mutable_source(), r.mutable_target()}) {
      auto* m = side->mutable_geodesics();
      for (auto v : ids) m->add_sample_vertices(v);
      for (float x : distances) m->add_distances(x);
    }
    r.mutable_options()->set_samples(static_cast<std::uint32_t>(ids.size()));
    r.mutable_options()->set_adaptive_sampling(false);
    return r;
  };
  const std::vector<std::uint32_t> ids = {0, 1, 2};
  const std::vector<std::vector<float>> bad = {
      {0, 1, 2, 1, 0, 1, 2, 1},                                      // 8 entries for 3 samples
      {0, 1, 2, 1, 0, 1, 5, 1, 0},                                   // asymmetric
      {0, -1, 2, -1, 0, 1, 2, 1, 0},                                 // negative
      {0, std::nanf(""), 2, std::nanf(""), 0, 1, 2, 1, 0},           // NaN
  };
  for (const auto& matrix : bad) {
    grpc::ClientContext ctx;
    v1::Job job;
    EXPECT_EQ(stub->SubmitJob(&ctx, matrix_job(matrix, ids), &job).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  }
  grpc::ClientContext ctx;
  v1::Job job;
  EXPECT_EQ(stub->SubmitJob(&ctx, matrix_job({0, 1, 2, 1, 0, 1, 2, 1, 0}, {0, 1, 1}), &job).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);  // repeated sample ids
  // Still serving.
  grpc::ClientContext last;
  auto reader = stub->SubmitAndWatch(&last, creature_job(2, 0.5, 20));
  v1::JobEvent e, fin;
  while (reader->Read(&e)) fin = e;
  EXPECT_TRUE(reader->Finish().ok());
  EXPECT_EQ(fin.finished().state(), v1::JOB_STATE_SUCCEEDED);
}

TEST(Server, UploadsAreContentAddressed) {
  Daemon d;
  auto stub = d.stub();
  const std::string bytes = off_bytes(make_creature({.subdivisions = 3}));
  std::string ids[2];
  for (int k = 0; k < 2; ++k) {
    grpc::ClientContext ctx;
    v1::MeshRef ref;
    auto writer = stub->UploadMesh(&ctx, &ref);
    v1::UploadMeshRequest part;
    part.mutable_header()->set_format(v1::MESH_FORMAT_OFF);
    part.mutable_header()->set_size_bytes(bytes.size());
    writer->Write(part);
    for (std::size_t at = 0; at < bytes.size(); at += 4096) {
      part.set_chunk(bytes.substr(at, 4096));
      writer->Write(part);
    }
    writer->WritesDone();
    ASSERT_TRUE(writer->Finish().ok());
    EXPECT_EQ(ref.already_stored(), k == 1);
    EXPECT_EQ(ref.vertices(), 642u);
    ids[k] = ref.mesh_id();
  }
  EXPECT_EQ(ids[0], ids[1]);
  EXPECT_EQ(ids[0].rfind("sha256:", 0), 0u);
}

// An upload may name its SHA-256: chunks sent out of order (a mesh that still parses) are
// refused naming both hashes, and nothing is stored; the right hash is accepted.
TEST(Server, AnUploadsHashIsCheckedAgainstItsBytes) {
  Daemon d;
  auto stub = d.stub();
  const std::string bytes = off_bytes(make_creature({.subdivisions = 3}));
  const auto upload = [&](const std::vector<std::string>& chunks, const std::string& sha256, v1::MeshRef* ref) {
    grpc::ClientContext ctx;
    auto writer = stub->UploadMesh(&ctx, ref);
    v1::UploadMeshRequest part;
    part.mutable_header()->set_format(v1::MESH_FORMAT_OFF);
    part.mutable_header()->set_size_bytes(bytes.size());
    part.mutable_header()->set_sha256(sha256);
    writer->Write(part);
    for (const auto& c : chunks) {
      part.set_chunk(c);
      writer->Write(part);
    }
    writer->WritesDone();
    return writer->Finish();
  };
  // The vertex lines of the first and second half swapped: the same size, still an OFF file.
  const std::string digest = isocorr::sha256_hex(bytes);
  const auto header_end = bytes.find('\n', bytes.find('\n') + 1) + 1;
  const std::string head = bytes.substr(0, header_end), body = bytes.substr(header_end);
  const auto mid = body.find('\n', body.size() / 2) + 1;
  const std::string swapped_body = body.substr(mid) + body.substr(0, mid);
  v1::MeshRef ref;
  const grpc::Status reordered = upload({head, swapped_body}, "sha256:" + digest, &ref);
  EXPECT_EQ(reordered.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(reordered.error_message().find(digest), std::string::npos) << reordered.error_message();
  EXPECT_NE(reordered.error_message().find(isocorr::sha256_hex(head + swapped_body)), std::string::npos);
  const grpc::Status malformed = upload({bytes}, "not-a-hash", &ref);
  EXPECT_EQ(malformed.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  ASSERT_TRUE(upload({bytes}, digest, &ref).ok());
  EXPECT_EQ(ref.mesh_id(), "sha256:" + digest);
  EXPECT_FALSE(ref.already_stored()) << "the refused uploads stored nothing";
}

TEST(Server, LandmarksOfLargeMeshesUseCoarseCopiesCachedApartFromFullShapes) {
  Daemon d({"--workers", "1"});
  auto stub = d.stub();
  auto run = [&](bool landmarks) {
    v1::SubmitJobRequest r = creature_job(6, 0.8, landmarks ? 100 : 30);  // 40962 vertices
    r.mutable_options()->set_landmarks_only(landmarks);
    r.mutable_options()->set_adaptive_sampling(false);
    return run_to_end(*stub, r);
  };
  const v1::Job first = run(true);
  ASSERT_EQ(first.state(), v1::JOB_STATE_SUCCEEDED) << first.error().message();
  EXPECT_FALSE(first.result().times().geodesics_cached());
  // Ids are the meshes' own, and each landmark lies on the right limb (identity truth).
  const TriangleMesh a = make_creature({.subdivisions = 6}), b = make_creature({.subdivisions = 6, .pose = 0.8});
  VertexPairs pairs;
  for (const auto& m : first.result().matches()) {
    ASSERT_LT(m.source_vertex(), a.n_vertices());
    ASSERT_LT(m.target_vertex(), b.n_vertices());
    pairs.source.push_back(m.source_vertex());
    pairs.target.push_back(m.target_vertex());
  }
  EXPECT_GE(pairs.source.size(), 5u);
  const GroundTruth gt = identity_ground_truth(a.n_vertices());
  auto ev = evaluate_map_on_meshes(a, b, pairs, &gt, 2);
  ASSERT_TRUE(ev) << ev.error().message;
  for (double e : ev->errors) EXPECT_LT(e, 0.15);
  // A full job on the same meshes prepares them in full; then both kinds hit the cache.
  const v1::Job full = run(false);
  ASSERT_EQ(full.state(), v1::JOB_STATE_SUCCEEDED) << full.error().message();
  EXPECT_FALSE(full.result().times().geodesics_cached());
  EXPECT_EQ(full.result().matches_size(), 30);
  EXPECT_TRUE(run(true).result().times().geodesics_cached());
}

TEST(Server, GeodesicsAreAJobOptionWithShapesCachedPerMethod) {
  Daemon d({"--workers", "1"});
  auto stub = d.stub();
  auto run = [&](v1::Geodesics method) {
    v1::SubmitJobRequest r = creature_job(3, 0.6, 30);
    r.mutable_options()->set_geodesics(method);
    r.mutable_options()->set_adaptive_sampling(false);
    return run_to_end(*stub, r);
  };
  const v1::Job dijkstra = run(v1::GEODESICS_DIJKSTRA);
  ASSERT_EQ(dijkstra.state(), v1::JOB_STATE_SUCCEEDED) << dijkstra.error().message();
  EXPECT_FALSE(dijkstra.result().times().geodesics_cached());
  // Hybrid (the default) prepares its own shapes; edge paths again hit the cache.
  const v1::Job hybrid = run(v1::GEODESICS_UNSPECIFIED);
  ASSERT_EQ(hybrid.state(), v1::JOB_STATE_SUCCEEDED) << hybrid.error().message();
  EXPECT_FALSE(hybrid.result().times().geodesics_cached());
  EXPECT_TRUE(run(v1::GEODESICS_DIJKSTRA).result().times().geodesics_cached());
  // An unknown method is refused at submission, naming the option.
  v1::SubmitJobRequest bad = creature_job(2, 0.6, 20);
  bad.mutable_options()->set_geodesics(static_cast<v1::Geodesics>(42));
  grpc::ClientContext ctx;
  v1::Job job;
  const grpc::Status st = stub->SubmitJob(&ctx, bad, &job);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("geodesics"), std::string::npos) << st.error_message();
}

TEST(Server, DistanceScaleIsAJobOptionAndReported) {
  Daemon d({"--workers", "1"});
  auto stub = d.stub();
  auto run = [&](v1::DistanceScale scale) {
    v1::SubmitJobRequest r = creature_job(3, 0.6, 30);
    r.mutable_options()->set_distance_scale(scale);
    r.mutable_options()->set_adaptive_sampling(false);
    return run_to_end(*stub, r);
  };
  const v1::Job area = run(v1::DISTANCE_SCALE_UNSPECIFIED);
  ASSERT_EQ(area.state(), v1::JOB_STATE_SUCCEEDED) << area.error().message();
  EXPECT_EQ(area.result().distance_scale(), "area");
  EXPECT_GT(area.result().distance_scale_ratio(), 0.8);
  EXPECT_LT(area.result().distance_scale_ratio(), 1.25);
  const v1::Job paper = run(v1::DISTANCE_SCALE_DIAMETER);
  ASSERT_EQ(paper.state(), v1::JOB_STATE_SUCCEEDED) << paper.error().message();
  EXPECT_EQ(paper.result().distance_scale(), "diameter");
  EXPECT_EQ(paper.result().distance_scale_ratio(), 1.0);
  v1::SubmitJobRequest bad = creature_job(2, 0.6, 20);
  bad.mutable_options()->set_distance_scale(static_cast<v1::DistanceScale>(7));
  grpc::ClientContext ctx;
  v1::Job job;
  const grpc::Status st = stub->SubmitJob(&ctx, bad, &job);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("distance_scale"), std::string::npos) << st.error_message();
}

}  // namespace
}  // namespace isocorr
