// The job database's identity: a server id drawn once per data directory and kept, and job
// orders never given out twice, even after retention forgets every job.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <set>
#include <string>

#include "isocorr/jobs/sqlite_job_store.h"

#include <memory>

namespace isocorr::jobs {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("isocorr_store_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

bool is_dns_label(const std::string& id) {
  return !id.empty() && id.size() <= 63 && id.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789-") == std::string::npos &&
         id.front() != '-' && id.back() != '-';
}

TEST(JobStore, ServerIdIsDrawnOncePerDataDirectoryAndKept) {
  const fs::path a = fresh_dir("a"), b = fresh_dir("b");
  std::string first;
  {
    auto store = SqliteJobStore::open(a);
    ASSERT_TRUE(store) << store.error().message;
    auto id = (*store)->server_id();
    ASSERT_TRUE(id) << id.error().message;
    first = *id;
    EXPECT_TRUE(is_dns_label(first)) << first;
    EXPECT_EQ(*(*store)->server_id(), first);
  }
  {
    auto reopened = SqliteJobStore::open(a);
    ASSERT_TRUE(reopened);
    EXPECT_EQ(*(*reopened)->server_id(), first) << "the id is kept across restarts";
  }
  auto other = SqliteJobStore::open(b);
  ASSERT_TRUE(other);
  EXPECT_NE(*(*other)->server_id(), first) << "another data directory draws its own";
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(JobStore, RandomServerIdsDiffer) {
  std::set<std::string> ids;
  for (int i = 0; i < 1000; ++i) ids.insert(random_server_id());
  EXPECT_EQ(ids.size(), 1000u);
  for (const auto& id : ids) EXPECT_TRUE(is_dns_label(id)) << id;
}

TEST(JobStore, OrdersAreNotReusedAfterRetentionForgetsEveryJob) {
  const fs::path dir = fresh_dir("orders");
  auto store = SqliteJobStore::open(dir);
  ASSERT_TRUE(store);
  EXPECT_EQ(*(*store)->next_order(), 1u);
  for (std::uint64_t order = 1; order <= 3; ++order) {
    JobSnapshot job;
    job.id = "s-" + std::to_string(order);
    job.spec = std::make_shared<const JobSpec>();
    job.state = JobState::kSucceeded;
    job.finished_unix = 1.0;  // long ago
    ASSERT_TRUE((*store)->save({order, job, "client:a", {}}));
  }
  EXPECT_EQ(*(*store)->next_order(), 4u);
  auto dropped = (*store)->apply_retention(3600, 1 << 20);
  ASSERT_TRUE(dropped);
  EXPECT_EQ(*dropped, 3u);
  std::vector<std::string> skipped;
  EXPECT_TRUE((*store)->load_all(&skipped)->empty());
  EXPECT_EQ(*(*store)->next_order(), 4u) << "forgotten jobs' ids stay used";
  store->reset();
  auto reopened = SqliteJobStore::open(dir);
  ASSERT_TRUE(reopened);
  EXPECT_EQ(*(*reopened)->next_order(), 4u);
  fs::remove_all(dir);
}

TEST(JobStore, AStoreThatKeepsNothingHasOneIdPerProcess) {
  auto store = SqliteJobStore::open({});
  ASSERT_TRUE(store);
  const std::string id = *(*store)->server_id();
  EXPECT_TRUE(is_dns_label(id));
  EXPECT_EQ(*(*store)->server_id(), id);
}

}  // namespace
}  // namespace isocorr::jobs
