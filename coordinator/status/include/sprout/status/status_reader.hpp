#pragma once
// The sweeps' part of STATUS (sweeps_status), computed on a thread of its own over a read-only connection: it
// counts every job of every sweep (about 2 s for 10^6 jobs), which the broker's thread must never wait for
// (issue 23: 20 clients looping STATUS held heartbeat answers back 25 s). The broker asks (request) and answers
// the STATUS messages waiting for it once a count made after their arrival is there (generation).
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

namespace sprout::status {

class StatusReader {
 public:
  // Opens `db_path` read-only on its thread. A count starts at most every max(kMinInterval, 2x the last count's
  // time), so that counting never takes more than a third of a core whatever the clients ask.
  explicit StatusReader(std::string db_path);
  ~StatusReader();
  StatusReader(const StatusReader&) = delete;
  StatusReader& operator=(const StatusReader&) = delete;

  static constexpr std::chrono::milliseconds kMinInterval{250};

  // Asks for a count that starts after now; returns the generation that count will have.
  std::uint64_t request();
  // The last count (every sweep's status, as sweeps_status) and its generation (0 before the first).
  std::pair<std::uint64_t, std::shared_ptr<const nlohmann::json>> latest() const;

 private:
  void run();

  const std::string path_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool wanted_ = false, counting_ = false, stopping_ = false;
  std::uint64_t generation_ = 0;  // of the last finished count
  std::shared_ptr<const nlohmann::json> sweeps_ = std::make_shared<const nlohmann::json>(nlohmann::json::array());
  std::thread thread_;  // last: starts once the rest is set
};

}  // namespace sprout::status
