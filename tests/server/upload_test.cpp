// Uploads as a shared server must take them: spooled to disk as they arrive (memory does not grow
// with held uploads), bounded together by their declared sizes, and dropped when idle.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "daemon_process.h"
#include "isocorr/mesh_id.h"

namespace isocorr {
namespace {

namespace v1 = ::isocorr::v1;
using namespace std::chrono_literals;
using testing::Daemon;

// An upload held open: its header and `send` bytes of chunks written, not finished.
struct HeldUpload {
  grpc::ClientContext ctx;
  v1::MeshRef ref;
  std::unique_ptr<grpc::ClientWriter<v1::UploadMeshRequest>> writer;
  bool opened = false;
  HeldUpload(v1::Correspondence::Stub& stub, std::size_t declared, std::size_t send) {
    writer = stub.UploadMesh(&ctx, &ref);
    v1::UploadMeshRequest part;
    part.mutable_header()->set_format(v1::MESH_FORMAT_OFF);
    part.mutable_header()->set_size_bytes(declared);
    opened = writer->Write(part);
    const std::string chunk(std::size_t{1} << 20, ' ');
    for (std::size_t at = 0; opened && at < send; at += chunk.size()) {
      part.set_chunk(chunk.substr(0, std::min(chunk.size(), send - at)));
      opened = writer->Write(part);
    }
  }
  grpc::Status finish() {
    writer->WritesDone();
    return writer->Finish();
  }
};

// Threads that keep every core busy while they live, as other work on a shared machine does.
class BusyCores {
 public:
  explicit BusyCores(unsigned count) {
    for (unsigned k = 0; k < count; ++k) {
      threads_.emplace_back([this] {
        while (!stop_.load(std::memory_order_relaxed)) {
        }
      });
    }
  }
  ~BusyCores() {
    stop_ = true;
    for (auto& t : threads_) t.join();
  }

 private:
  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;
};

// With the cores busy the daemon reads its uploads late, so what it holds is bounded by its
// receive window (4 MiB a call: at most 8 x 4 MiB here) and a chunk being written per call, not by
// how fast the client sends.
TEST(Uploads, HeldUploadsAreSpooledNotHeldInMemory) {
  Daemon d({"--max-job-memory-mb", "16", "--cache-mb", "16", "--max-upload-mb", "128", "--max-uploads-mb", "1024"});
  ASSERT_TRUE(d.started());
  auto stub = d.stub();
  const std::size_t before = d.rss_bytes();
  std::vector<std::unique_ptr<HeldUpload>> held;
  {
    const BusyCores busy(std::thread::hardware_concurrency() + 1);
    for (int k = 0; k < 8; ++k) {
      held.push_back(std::make_unique<HeldUpload>(*stub, std::size_t{100} << 20, std::size_t{40} << 20));
      ASSERT_TRUE(held.back()->opened) << k;
    }
  }
  std::this_thread::sleep_for(300ms);  // the last chunks reach the spool
  const std::size_t during = d.rss_bytes();
  std::printf("daemon RSS with 8 held 100 MiB uploads (40 MiB sent each): %zu MiB (%zu MiB before)\n", during >> 20,
              before >> 20);
  EXPECT_LT(during, before + (std::size_t{64} << 20)) << "320 MiB received must not sit in memory";
  for (auto& h : held) EXPECT_FALSE(h->finish().ok()) << "incomplete uploads are refused";
}

TEST(Uploads, DeclaredBytesInFlightAreBoundedAndReleased) {
  Daemon d({"--max-upload-mb", "128", "--max-uploads-mb", "150"});
  ASSERT_TRUE(d.started());
  auto stub = d.stub();
  auto first = std::make_unique<HeldUpload>(*stub, std::size_t{100} << 20, std::size_t{1} << 20);
  ASSERT_TRUE(first->opened);
  std::this_thread::sleep_for(100ms);
  HeldUpload second(*stub, std::size_t{100} << 20, 0);
  const grpc::Status refused = second.finish();
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << refused.error_message();
  EXPECT_NE(refused.error_message().find("150 MiB"), std::string::npos) << refused.error_message();
  EXPECT_FALSE(first->finish().ok());
  first.reset();
  // The first one's share is free again: a real mesh uploads.
  const std::string bytes = testing::off_bytes(make_creature({.subdivisions = 2}));
  grpc::ClientContext ctx;
  v1::MeshRef ref;
  auto writer = stub->UploadMesh(&ctx, &ref);
  v1::UploadMeshRequest part;
  part.mutable_header()->set_format(v1::MESH_FORMAT_OFF);
  part.mutable_header()->set_size_bytes(bytes.size());
  part.mutable_header()->set_sha256(sha256_hex(bytes));
  writer->Write(part);
  part.set_chunk(bytes);
  writer->Write(part);
  writer->WritesDone();
  EXPECT_TRUE(writer->Finish().ok());
  EXPECT_EQ(ref.mesh_id(), mesh_id_of(bytes));
}

TEST(Uploads, AnIdleUploadIsDroppedAndTheDaemonServesOn) {
  Daemon d({"--upload-idle-seconds", "0.5", "--max-uploads-mb", "8"});
  ASSERT_TRUE(d.started());
  auto stub = d.stub();
  HeldUpload idle(*stub, std::size_t{6} << 20, std::size_t{1} << 20);
  ASSERT_TRUE(idle.opened);
  std::this_thread::sleep_for(1500ms);
  const grpc::Status dropped = idle.finish();
  EXPECT_FALSE(dropped.ok());
  EXPECT_NE(d.log().find("upload"), std::string::npos);
  // Its share of the bound was released: another 6 MiB upload is admitted (and refused only as
  // incomplete).
  HeldUpload next(*stub, std::size_t{6} << 20, 0);
  const grpc::Status s = next.finish();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << s.error_message();
  EXPECT_TRUE(d.alive());
}

}  // namespace
}  // namespace isocorr
