#include "isocorr/util/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace isocorr {
namespace {

// The chunks of one parallel_for call.
struct Group {
  explicit Group(std::size_t chunks) : pending(chunks) {}
  std::atomic<std::size_t> pending;
  std::mutex mutex;                 // guards error and the wait on `done`
  std::condition_variable done;
  std::exception_ptr error;         // the first exception a chunk threw
};

struct Task {
  const std::function<void(std::size_t, std::size_t)>* body = nullptr;
  std::size_t begin = 0, end = 0;
  Group* group = nullptr;
};

void run_task(const Task& t) {
  try {
    (*t.body)(t.begin, t.end);
  } catch (...) {
    const std::lock_guard<std::mutex> lock(t.group->mutex);
    if (!t.group->error) t.group->error = std::current_exception();
  }
  // Under the lock: the waiter destroys the group only after taking the lock and seeing 0, so
  // this thread has let go of it by then.
  const std::lock_guard<std::mutex> lock(t.group->mutex);
  if (t.group->pending.fetch_sub(1) == 1) t.group->done.notify_all();
}

// Worker threads waiting for chunks; grown on demand, joined at process exit.
class Pool {
 public:
  static Pool& instance() {
    static Pool pool;
    return pool;
  }
  ~Pool() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    for (auto& t : threads_) t.join();
  }
  // Queues the tasks, starting threads until there are at least `workers`.
  void submit(const std::vector<Task>& tasks, std::size_t workers) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      while (threads_.size() < workers) threads_.emplace_back([this] { loop(); });
      queue_.insert(queue_.end(), tasks.begin(), tasks.end());
    }
    wake_.notify_all();
  }
  // Runs one queued task on the calling thread, one of `group`'s when there is one (a caller
  // waiting for its own chunks takes them before others': taking another call's could leave it
  // waiting for its own on another thread, with nothing left to do); false when none was queued.
  bool run_one(const Group* group) {
    Task t;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (queue_.empty()) return false;
      auto it = std::find_if(queue_.begin(), queue_.end(), [group](const Task& q) { return q.group == group; });
      if (it == queue_.end()) it = queue_.begin();
      t = *it;
      queue_.erase(it);
    }
    run_task(t);
    return true;
  }
  std::size_t threads() {
    const std::lock_guard<std::mutex> lock(mutex_);
    return threads_.size();
  }

 private:
  void loop() {
    for (;;) {
      Task t;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
        if (queue_.empty()) return;  // stopping
        t = queue_.front();
        queue_.pop_front();
      }
      run_task(t);
    }
  }
  std::mutex mutex_;  // guards queue_, threads_, stopping_
  std::condition_variable wake_;
  std::deque<Task> queue_;
  std::vector<std::thread> threads_;
  bool stopping_ = false;
};

}  // namespace

unsigned default_thread_count() { return std::max(1u, std::thread::hardware_concurrency()); }

std::size_t parallel_pool_threads() { return Pool::instance().threads(); }

void parallel_for(std::size_t n, unsigned threads,
                  const std::function<void(std::size_t, std::size_t)>& body) {
  if (threads == 0) threads = default_thread_count();
  const std::size_t t = std::min<std::size_t>(threads, n);
  if (t <= 1) {
    if (n > 0) body(0, n);
    return;
  }
  const std::size_t chunk = (n + t - 1) / t;
  std::vector<Task> tasks;
  std::size_t chunks = 1;
  for (std::size_t k = 1; k < t; ++k) chunks += k * chunk < n ? 1 : 0;
  Group group(chunks);
  for (std::size_t k = 1; k < t; ++k) {
    const std::size_t b = k * chunk, e = std::min(n, b + chunk);
    if (b < e) tasks.push_back({&body, b, e, &group});
  }
  Pool& pool = Pool::instance();
  pool.submit(tasks, t - 1);
  run_task({&body, 0, std::min(n, chunk), &group});
  // While chunks are left, help with queued ones (this call's or a nested call's), then wait.
  while (group.pending.load() > 0 && pool.run_one(&group)) {
  }
  std::unique_lock<std::mutex> lock(group.mutex);
  group.done.wait(lock, [&] { return group.pending.load() == 0; });
  if (group.error) std::rethrow_exception(group.error);
}

void parallel_for_dynamic(std::size_t n, unsigned threads, std::size_t grain,
                          const std::function<void(std::size_t, std::size_t)>& body) {
  if (threads == 0) threads = default_thread_count();
  grain = std::max<std::size_t>(1, grain);
  const std::size_t blocks = (n + grain - 1) / grain;
  std::atomic<std::size_t> next{0};
  parallel_for(std::min<std::size_t>(threads, blocks), threads, [&](std::size_t, std::size_t) {
    for (std::size_t b = next.fetch_add(1); b < blocks; b = next.fetch_add(1)) {
      body(b * grain, std::min(n, (b + 1) * grain));
    }
  });
}

}  // namespace isocorr
