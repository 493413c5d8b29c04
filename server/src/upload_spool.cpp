#include "isocorr/server/upload_spool.h"

#include <sstream>

namespace isocorr::server {

using Clock = std::chrono::steady_clock;

Upload::Upload(UploadSpool& spool, std::uint64_t id, std::size_t declared, std::filesystem::path file)
    : spool_(spool), id_(id), declared_(declared), file_(std::move(file)) {
  if (!file_.empty()) out_.open(file_, std::ios::binary | std::ios::trunc);
}

Upload::~Upload() {
  out_.close();
  if (!file_.empty()) {
    std::error_code ec;
    std::filesystem::remove(file_, ec);
  }
  spool_.end(id_, declared_);
}

Status Upload::append(std::string_view chunk) {
  if (file_.empty()) {
    memory_.append(chunk);
  } else {
    out_.write(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    if (!out_) return Error{ErrorCode::kIo, "cannot write the upload to " + file_.string() + " (disk full?)"};
  }
  hash_.update(chunk);
  received_ += chunk.size();
  spool_.touch(id_);
  return Ok{};
}

Result<std::string> Upload::bytes() {
  if (file_.empty()) return std::move(memory_);
  out_.close();
  std::ifstream in(file_, std::ios::binary);
  std::string out(received_, '\0');
  if (!in.read(out.data(), static_cast<std::streamsize>(out.size()))) {
    return Error{ErrorCode::kIo, "cannot read the upload back from " + file_.string()};
  }
  return out;
}

bool Upload::timed_out() const {
  const std::lock_guard<std::mutex> lock(spool_.mutex_);
  auto it = spool_.active_.find(id_);
  return it != spool_.active_.end() && it->second.dropped;
}

UploadSpool::UploadSpool(std::filesystem::path dir, UploadLimits limits) : dir_(std::move(dir)), limits_(limits) {
  if (!dir_.empty()) {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);  // parts of uploads a crash interrupted
    std::filesystem::create_directories(dir_, ec);
  }
  watchdog_ = std::thread([this] { watch_idle(); });
}

UploadSpool::~UploadSpool() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  watchdog_.join();
}

Result<std::unique_ptr<Upload>> UploadSpool::begin(std::size_t declared, std::function<void()> drop) {
  std::uint64_t id = 0;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (in_flight_ + declared > limits_.max_bytes_in_flight) {
      return Error{ErrorCode::kResourceExhausted,
                   "uploads of " + std::to_string(in_flight_ >> 20) + " MiB are in progress; with this one's " +
                       std::to_string(declared >> 20) + " MiB that is above the server's limit of " +
                       std::to_string(limits_.max_bytes_in_flight >> 20) + " MiB; try again later"};
    }
    in_flight_ += declared;
    id = next_id_++;
    active_[id] = {Clock::now(), std::move(drop), false};
  }
  const std::filesystem::path file = dir_.empty() ? std::filesystem::path() : dir_ / (std::to_string(id) + ".part");
  std::unique_ptr<Upload> upload(new Upload(*this, id, declared, file));
  if (!file.empty() && !upload->out_) return Error{ErrorCode::kIo, "cannot create " + file.string()};
  return upload;
}

std::size_t UploadSpool::bytes_in_flight() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return in_flight_;
}

void UploadSpool::touch(std::uint64_t id) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = active_.find(id); it != active_.end()) it->second.last = Clock::now();
}

void UploadSpool::end(std::uint64_t id, std::size_t declared) {
  const std::lock_guard<std::mutex> lock(mutex_);
  active_.erase(id);
  in_flight_ -= declared;
}

void UploadSpool::watch_idle() {
  std::unique_lock<std::mutex> lock(mutex_);
  const auto period = std::min<Clock::duration>(limits_.idle_timeout / 4 + std::chrono::milliseconds(1),
                                                std::chrono::milliseconds(1000));
  while (!stopping_) {
    wake_.wait_for(lock, period, [this] { return stopping_; });
    const auto now = Clock::now();
    for (auto& [id, a] : active_) {
      if (!a.dropped && now - a.last > limits_.idle_timeout) {
        a.dropped = true;
        if (a.drop) a.drop();  // cancels the call: its pending Read returns false
      }
    }
  }
}

}  // namespace isocorr::server
