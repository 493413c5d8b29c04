// Fair shares within a priority (fair_share.h): the tags themselves, then the order in which a
// JobManager serves several clients — in turn, by weight, a late client next in line, priorities
// still first, and the order kept over a restart.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "isocorr/jobs/fair_share.h"
#include "isocorr/jobs/job_manager.h"
#include "isocorr/jobs/mesh_store.h"
#include "isocorr/jobs/shape_cache.h"
#include "isocorr/jobs/sqlite_job_store.h"
#include "isocorr/mesh/mesh_io.h"
#include "isocorr/mesh/procedural_shapes.h"

namespace isocorr::jobs {
namespace {

using namespace std::chrono_literals;

TEST(FairShare, AClientsJobsFollowOneAnotherAndANewClientStartsAtTheVirtualTime) {
  FairShare fair;
  const FairTag a0 = fair.admit(0, "alice", 1), a1 = fair.admit(0, "alice", 1), a2 = fair.admit(0, "alice", 1);
  EXPECT_EQ(a0.start, 0);
  EXPECT_EQ(a1.start, 1);
  EXPECT_EQ(a2.start, 2);
  fair.started(0, a0);
  fair.started(0, a1);
  EXPECT_EQ(fair.virtual_time(0), 1);
  const FairTag b0 = fair.admit(0, "bob", 1);
  EXPECT_EQ(b0.start, 1) << "a newcomer is next in line, before alice's third job";
  EXPECT_LT(b0.start, a2.start);
  const FairTag heavy = fair.admit(0, "carol", 4);
  EXPECT_DOUBLE_EQ(heavy.finish - heavy.start, 0.25) << "weight 4: a quarter of a turn per job";
  EXPECT_EQ(fair.admit(5, "alice", 1).start, 0) << "each priority has its own virtual time and tags";
}

TEST(FairShare, AnIdleClientStartsAfreshWithNoDebtFromCancelledJobs) {
  FairShare fair;
  std::vector<FairTag> tags;
  for (int i = 0; i < 10; ++i) tags.push_back(fair.admit(0, "alice", 1));
  for (const auto& t : tags) fair.ended(0, "alice", t);  // all cancelled
  EXPECT_EQ(fair.admit(0, "alice", 1).start, 0);
  EXPECT_EQ(next_fair_tag(3, 1, 0).finish, 4) << "a weight of 0 counts as 1";
  EXPECT_EQ(next_fair_tag(3, 7, 2).start, 7);
}

// A generated pair small enough that a job takes a fraction of a second.
JobSpec small_job(std::int64_t priority = 0) {
  JobSpec spec;
  for (auto* side : {&spec.source, &spec.target}) {
    side->kind = ShapeInput::Kind::kInlineMesh;
    side->inline_format = MeshFormat::kOff;
  }
  spec.source.inline_bytes = mesh_to_off_text(make_creature({.subdivisions = 1}));
  spec.target.inline_bytes = mesh_to_off_text(make_creature({.subdivisions = 1, .pose = 0.3}));
  spec.options.samples = 12;
  spec.options.seed = 1;
  spec.options.threads = 1;
  spec.options.ga.max_generations = 10;
  spec.options.adaptive = false;
  spec.priority = priority;
  return spec;
}

struct Queue {
  MeshStore meshes{{}, {.max_bytes = 8 << 20, .max_vertices = 100000, .max_faces = 200000}};
  ShapeCache cache{64 << 20};
  std::unique_ptr<JobStore> store;
  explicit Queue(const std::filesystem::path& dir = {}) : store(std::move(SqliteJobStore::open(dir).value())) {}
  static JobManagerOptions options(std::map<std::string, double> weights = {}) {
    JobManagerOptions o;
    o.workers = 1;
    o.start_workers = false;
    o.share_weights = std::move(weights);
    return o;
  }
};

// The clients of the queued jobs, in the order the queue will serve them (queue positions).
std::string served_order(const JobManager& jobs, const std::vector<std::pair<std::string, std::string>>& submitted) {
  std::vector<std::string> by_position(submitted.size(), "?");
  for (const auto& [id, client] : submitted) {
    auto job = jobs.get(id);
    if (job && job->state == JobState::kQueued && job->queue_position < by_position.size()) {
      by_position[job->queue_position] = client;
    }
  }
  std::string out;
  for (const auto& c : by_position) out += c;
  return out;
}

TEST(FairQueue, ClientsAreServedInTurnWithinAPriority) {
  Queue q;
  JobManager jobs(q.meshes, q.cache, *q.store, Queue::options());
  std::vector<std::pair<std::string, std::string>> submitted;
  const auto submit = [&](const std::string& client, std::int64_t priority = 0) {
    auto job = jobs.submit(small_job(priority), "", "client:" + client);
    ASSERT_TRUE(job) << job.error().message;
    submitted.emplace_back(job->id, client);
  };
  for (int i = 0; i < 5; ++i) submit("a");
  for (int i = 0; i < 2; ++i) submit("b");
  submit("c");
  EXPECT_EQ(served_order(jobs, submitted), "abcabaaa");
  submit("u", 1);
  EXPECT_EQ(served_order(jobs, submitted), "uabcabaaa") << "a higher priority still goes first";
}

TEST(FairQueue, AClientOfWeightTwoIsServedTwiceAsOften) {
  Queue q;
  JobManager jobs(q.meshes, q.cache, *q.store, Queue::options({{"client:a", 2.0}}));
  std::vector<std::pair<std::string, std::string>> submitted;
  for (const char* client : {"a", "a", "a", "a", "a", "a", "b", "b", "b"}) {
    auto job = jobs.submit(small_job(), "", std::string("client:") + client);
    ASSERT_TRUE(job) << job.error().message;
    submitted.emplace_back(job->id, client);
  }
  // a's tags 0, .5, 1, 1.5, 2, 2.5; b's 0, 1, 2 (ties in submission order).
  EXPECT_EQ(served_order(jobs, submitted), "abaabaaba");
}

// The experiment in miniature: one client queues a batch, another submits one job once
// the first has started; the second client's job is the next to run, not the last.
TEST(FairQueue, ALateClientsJobRunsNextNotBehindTheBatch) {
  Queue q;
  auto options = Queue::options();
  options.start_workers = true;
  JobManager jobs(q.meshes, q.cache, *q.store, options);
  std::vector<std::string> batch;
  for (int i = 0; i < 6; ++i) {
    auto job = jobs.submit(small_job(), "", "client:alice");
    ASSERT_TRUE(job) << job.error().message;
    batch.push_back(job->id);
  }
  for (int i = 0; i < 3000 && jobs.get(batch[0])->state == JobState::kQueued; ++i) std::this_thread::sleep_for(1ms);
  auto bob = jobs.submit(small_job(), "", "client:bob");
  ASSERT_TRUE(bob);
  for (int i = 0; i < 30000 && !is_finished(jobs.get(batch.back())->state); ++i) std::this_thread::sleep_for(1ms);
  const auto started = [&](const std::string& id) { return jobs.get(id)->started_unix; };
  ASSERT_TRUE(is_finished(jobs.get(bob->id)->state));
  ASSERT_GT(started(bob->id), 0);
  // One worker: bob's job starts right after alice's first, before her second.
  EXPECT_GT(started(bob->id), started(batch[0]));
  for (std::size_t i = 1; i < batch.size(); ++i) EXPECT_LT(started(bob->id), started(batch[i])) << "alice's job " << i;
}

TEST(FairQueue, TheFairOrderSurvivesARestart) {
  const auto dir = std::filesystem::temp_directory_path() / ("isocorr_fair_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::vector<std::pair<std::string, std::string>> submitted;
  {
    Queue q(dir);
    JobManager jobs(q.meshes, q.cache, *q.store, Queue::options());
    for (const char* client : {"a", "a", "a", "b"}) {
      auto job = jobs.submit(small_job(), "", std::string("client:") + client);
      ASSERT_TRUE(job) << job.error().message;
      submitted.emplace_back(job->id, client);
    }
    EXPECT_EQ(served_order(jobs, submitted), "abaa");
  }
  Queue q(dir);
  JobManager jobs(q.meshes, q.cache, *q.store, Queue::options());
  EXPECT_EQ(served_order(jobs, submitted), "abaa");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace isocorr::jobs
