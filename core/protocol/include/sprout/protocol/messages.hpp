#pragma once
// Messages of PROTOCOL.md section 3: one JSON object per ZeroMQ frame, each with "v" and "type".
// Parsing validates the envelope; typed field access names the message type and the field on error.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace sprout::protocol {

inline constexpr int kProtocolVersion = 1;
inline constexpr std::size_t kMaxMessageBytes = 64u << 20;
inline constexpr std::size_t kMaxSweepTextBytes = 4u << 20;  // a SUBMIT's sweep file (PROTOCOL.md 3.5)
inline constexpr std::size_t kMaxWorkerInfoBytes = 4096;     // a READY's info, as JSON text (PROTOCOL.md 3.3)

namespace msg {
// Worker -> coordinator.
inline constexpr std::string_view kReady = "READY", kHeartbeat = "HEARTBEAT", kResult = "RESULT", kFailed = "FAILED",
                                  kHandback = "HANDBACK", kBye = "BYE";
// Coordinator -> worker.
inline constexpr std::string_view kWelcome = "WELCOME", kLease = "LEASE", kAck = "ACK", kCancel = "CANCEL",
                                  kDrain = "DRAIN", kError = "ERROR";
// Client <-> coordinator.
inline constexpr std::string_view kSubmit = "SUBMIT", kSubmitted = "SUBMITTED", kStatus = "STATUS",
                                  kStatusReply = "STATUS_REPLY", kCancelSweep = "CANCEL_SWEEP",
                                  kRetrySweep = "RETRY_SWEEP", kDrainWorker = "DRAIN_WORKER", kDone = "DONE";
}  // namespace msg

// A parsed message: its type and the whole object.
struct Message {
  std::string type;
  nlohmann::json body;

  // Field accessors: throw util::InputError naming the type and field when missing or mistyped.
  const std::string& string_field(const char* name) const;
  std::int64_t int_field(const char* name) const;
  double number_field(const char* name) const;
  bool bool_field(const char* name) const;
  const nlohmann::json& array_field(const char* name) const;
  const nlohmann::json& object_field(const char* name) const;
  std::vector<std::string> string_array_field(const char* name) const;
};

// A message of `type` with `fields` (an object) and the protocol version.
nlohmann::json make_message(std::string_view type, nlohmann::json fields = nlohmann::json::object());
// The wire form of a message.
std::string encode(const nlohmann::json& message);
// Parses one frame; throws util::InputError (not JSON, not an object, wrong version, no type).
Message decode(std::string_view frame);

}  // namespace sprout::protocol
