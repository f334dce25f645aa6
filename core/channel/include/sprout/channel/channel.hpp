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
// Connections waiting to be accepted (ZeroMQ's BACKLOG): enough for ten thousand workers connecting at once.
inline constexpr int kListenBacklog = 16384;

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

// What happened to a DEALER's connection, from its socket monitor. A refused handshake is silent on the socket
// itself: libzmq drops the connection for good (no reconnect) and a blocking send would wait forever.
enum class ConnectionEvent {
  connected,         // the handshake succeeded
  disconnected,      // the connection closed (the peer died, or closed it during the handshake)
  refused_key,       // the coordinator's ZAP handler denied this CURVE key
  refused_handshake  // the handshake failed: CURVE on one side only, or another protocol error
};

// The likely cause of a failed connection, for a message: what to check. `curve`: this side uses CURVE.
std::string refusal_cause(ConnectionEvent event, bool curve);

class Dealer {
 public:
  // With `curve` the socket is a CURVE client of the coordinator whose public key it holds. `watch_connection`
  // starts a socket monitor for next_event() (a second socket: benchmarks holding thousands do without).
  Dealer(zmq::context_t& context, const std::string& endpoint, const ClientCurve* curve = nullptr,
         bool watch_connection = false);
  ~Dealer();
  Dealer(const Dealer&) = delete;
  Dealer& operator=(const Dealer&) = delete;
  // Waits up to `timeout` for a message; a malformed one throws util::InputError.
  std::optional<protocol::Message> receive(std::chrono::milliseconds timeout);
  // Queues a message without blocking; false when it cannot (no connection to queue it for, or a full queue).
  bool send(const nlohmann::json& message);
  // The next event of the connection, if one happened and it is watched (never waits).
  std::optional<ConnectionEvent> next_event();
  // Whether a handshake has succeeded on this socket.
  bool ever_connected() const { return ever_connected_; }
  zmq::socket_t& socket() { return socket_; }

 private:
  zmq::socket_t socket_;
  std::optional<zmq::socket_t> events_;  // the PAIR end of the socket's monitor, when watched
  bool ever_connected_ = false;
};

// One request and its reply (for clients): sends `request` and waits up to `timeout` for the reply with the
// same request_id. Returns nullopt on timeout. When nothing accepted the connection within `connect_timeout`
// (no coordinator there) it throws util::Error naming the endpoint at once.
std::optional<protocol::Message> request(zmq::context_t& context, const std::string& endpoint, nlohmann::json request,
                                         std::chrono::milliseconds timeout, const ClientCurve* curve = nullptr,
                                         std::chrono::milliseconds connect_timeout = std::chrono::seconds(5));

}  // namespace sprout::channel
