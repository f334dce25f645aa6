#pragma once
// ZeroMQ sockets for the messages of PROTOCOL.md section 3: a ROUTER for the coordinator, a DEALER for
// workers and clients. One JSON frame per message. "No message yet" is std::nullopt; a real socket failure
// throws zmq::error_t. Not thread-safe: one thread per channel.
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <zmq.hpp>

#include "sprout/channel/curve.hpp"
#include "sprout/protocol/messages.hpp"

namespace sprout::channel {

// True when a tcp endpoint binds only to a loopback address (127.0.0.0/8, localhost, [::1]); ipc and inproc
// count as local.
bool is_local_endpoint(const std::string& endpoint);

// A frame received by the router: who sent it and the raw bytes (decode them with protocol::decode).
struct Incoming {
  std::string peer;   // ZeroMQ routing identity
  std::string frame;  // the payload; empty when the peer sent several frames (malformed)
  bool multipart = false;
};

// The router's high-water mark per peer and direction (ZeroMQ's SNDHWM and RCVHWM, in messages).
inline constexpr int kPeerQueueMessages = 1000;

class Router {
 public:
  // Binds to endpoint (e.g. "tcp://127.0.0.1:5555", "tcp://127.0.0.1:*" for an OS-chosen port). With `curve`
  // the socket is a CURVE server: only clients admitted by the context's ZapHandler get through.
  Router(zmq::context_t& context, const std::string& endpoint, const ServerCurve* curve = nullptr);
  // The endpoint actually bound (with the chosen port).
  const std::string& endpoint() const { return endpoint_; }
  // Waits up to `timeout` for one frame.
  std::optional<Incoming> receive(std::chrono::milliseconds timeout);
  // Sends a message to a peer; a vanished peer's message is dropped (returns false).
  bool send(const std::string& peer, const nlohmann::json& message);
  zmq::socket_t& socket() { return socket_; }

 private:
  zmq::socket_t socket_;
  std::string endpoint_;
};

class Dealer {
 public:
  // With `curve` the socket is a CURVE client of the coordinator whose public key it holds.
  Dealer(zmq::context_t& context, const std::string& endpoint, const ClientCurve* curve = nullptr);
  // Waits up to `timeout` for a message; a malformed one throws util::InputError.
  std::optional<protocol::Message> receive(std::chrono::milliseconds timeout);
  void send(const nlohmann::json& message);
  zmq::socket_t& socket() { return socket_; }

 private:
  zmq::socket_t socket_;
};

// One request and its reply (for clients): sends `request` and waits up to `timeout` for the reply with the
// same request_id. Returns nullopt on timeout.
std::optional<protocol::Message> request(zmq::context_t& context, const std::string& endpoint, nlohmann::json request,
                                         std::chrono::milliseconds timeout, const ClientCurve* curve = nullptr);

}  // namespace sprout::channel
