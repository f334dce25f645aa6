#include "sprout/status/status_reader.hpp"

#include <spdlog/spdlog.h>

#include <optional>

#include "sprout/status/status.hpp"
#include "sprout/store/store.hpp"

namespace sprout::status {

StatusReader::StatusReader(std::string db_path) : path_(std::move(db_path)), thread_([this] { run(); }) {}

StatusReader::~StatusReader() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

std::uint64_t StatusReader::request() {
  std::lock_guard lock(mutex_);
  wanted_ = true;
  wake_.notify_all();
  return generation_ + (counting_ ? 2 : 1);  // a count running now started before the request: the one after it
}

std::pair<std::uint64_t, std::shared_ptr<const nlohmann::json>> StatusReader::latest() const {
  std::lock_guard lock(mutex_);
  return {generation_, sweeps_};
}

void StatusReader::run() {
  std::unique_ptr<store::Store> store;
  auto next_start = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stopping_ || wanted_; });
    wake_.wait_until(lock, next_start, [&] { return stopping_; });
    if (stopping_) return;
    wanted_ = false;
    counting_ = true;
    lock.unlock();
    const auto start = std::chrono::steady_clock::now();
    std::optional<nlohmann::json> sweeps;
    try {
      if (!store) store = std::make_unique<store::Store>(store::Store::open_read_only(path_));
      sweeps = sweeps_status(*store);
    } catch (const std::exception& e) {
      spdlog::error("status: cannot count the sweeps' jobs: {}", e.what());
      store.reset();  // opened again at the next count
    }
    next_start = start + std::max<std::chrono::steady_clock::duration>(kMinInterval, 2 * (std::chrono::steady_clock::now() - start));
    lock.lock();
    // A failed count keeps the last one (a reply is never an empty list because of a read error); the waiting
    // STATUS are still answered.
    if (sweeps) sweeps_ = std::make_shared<const nlohmann::json>(std::move(*sweeps));
    ++generation_;
    counting_ = false;
  }
}

}  // namespace sprout::status
