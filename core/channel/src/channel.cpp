#include "sprout/channel/channel.hpp"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <random>

#include "sprout/util/error.hpp"

namespace sprout::channel {

bool is_local_endpoint(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return true;
  if (endpoint.rfind("tcp://", 0) != 0) return false;
  const std::string host = endpoint.substr(6, endpoint.rfind(':') - 6);
  return host == "localhost" || host == "[::1]" || host.rfind("127.", 0) == 0;
}

namespace {
// ZeroMQ binds to addresses and interface names, not host names: it would look for an interface named "localhost".
std::string bind_address(const std::string& endpoint) {
  const std::string localhost = "tcp://localhost:";
  if (endpoint.rfind(localhost, 0) == 0) return "tcp://127.0.0.1:" + endpoint.substr(localhost.size());
  return endpoint;
}
}  // namespace

Router::Router(zmq::context_t& context, const std::string& endpoint, const ServerCurve* curve)
    : socket_(context, zmq::socket_type::router) {
  socket_.set(zmq::sockopt::linger, 0);
  if (curve) {
    socket_.set(zmq::sockopt::curve_server, 1);
    socket_.set(zmq::sockopt::curve_secretkey, curve->secret_key);
    socket_.set(zmq::sockopt::zap_domain, "sprout");
  }
  socket_.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(protocol::kMaxMessageBytes));
  // Per peer: a peer that sends without reading gets at most this many replies queued (later ones are dropped),
  // so it cannot grow the coordinator's memory; a worker or client has a few messages in flight at most.
  socket_.set(zmq::sockopt::sndhwm, kPeerQueueMessages);
  socket_.set(zmq::sockopt::rcvhwm, kPeerQueueMessages);
  // ZeroMQ's listen backlog of 100 drops the SYNs of a cluster's workers starting at once (a Slurm array, a
  // coordinator restart): each one then waits for TCP's retransmission, 1 s, 3 s, 7 s... The kernel caps this at
  // net.core.somaxconn.
  socket_.set(zmq::sockopt::backlog, kListenBacklog);
  try {
    socket_.bind(bind_address(endpoint));
  } catch (const zmq::error_t& e) {
    if (e.num() != ENODEV && e.num() != EINVAL) throw;
    throw util::InputError(std::string("cannot bind: ") + e.what(),
                           {endpoint, "", "", "tcp://ADDRESS:PORT with an address of this machine (or localhost), "
                                              "or ipc://PATH"});
  }
  endpoint_ = socket_.get(zmq::sockopt::last_endpoint);
}

namespace {
// One part without blocking, or after waiting up to `timeout`. Tries first without polling: under load a message
// is usually waiting, and zmq_poll costs a system call each time.
bool receive_first(zmq::socket_t& socket, zmq::message_t& part, std::chrono::milliseconds timeout) {
  if (socket.recv(part, zmq::recv_flags::dontwait)) return true;
  if (timeout.count() <= 0) return false;
  zmq::pollitem_t item{socket.handle(), 0, ZMQ_POLLIN, 0};
  if (zmq::poll(&item, 1, timeout) == 0) return false;
  return socket.recv(part, zmq::recv_flags::dontwait).has_value();
}
}  // namespace

std::optional<Incoming> Router::receive(std::chrono::milliseconds timeout) {
  Incoming in;
  zmq::message_t part;
  if (!receive_first(socket_, part, timeout)) return std::nullopt;
  in.peer = part.to_string();
  int frames = 0;
  while (socket_.get(zmq::sockopt::rcvmore)) {
    if (!socket_.recv(part, zmq::recv_flags::none)) break;
    if (++frames == 1) in.frame = part.to_string();
  }
  if (frames != 1) {
    in.multipart = true;
    in.frame.clear();
  }
  return in;
}

bool Router::send(const std::string& peer, const nlohmann::json& message) {
  const std::string text = protocol::encode(message);
  try {
    if (!socket_.send(zmq::buffer(peer), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) return false;
    return socket_.send(zmq::buffer(text), zmq::send_flags::dontwait).has_value();
  } catch (const zmq::error_t& e) {
    if (e.num() == EHOSTUNREACH) return false;
    throw;
  }
}

std::string refusal_cause(ConnectionEvent event, bool curve) {
  switch (event) {
    case ConnectionEvent::refused_key:
      return curve ? "the coordinator refused this CURVE key: is its public key in the coordinator's --authorized-keys?"
                   : "the coordinator refused the connection: it may require CURVE (--curve-server-key and --curve-secret)";
    case ConnectionEvent::refused_handshake:
      return curve ? "the CURVE handshake failed: is --curve-server-key the coordinator's public key, and does it use "
                     "CURVE?"
                   : "the handshake failed: the coordinator may require CURVE (--curve-server-key and --curve-secret)";
    case ConnectionEvent::disconnected:
      return curve ? "the coordinator closed the connection during the CURVE handshake: is --curve-server-key its "
                     "public key?"
                   : "the coordinator closed the connection during the handshake";
    case ConnectionEvent::connected: break;
  }
  return "connected";
}

namespace {
constexpr int kWatchedEvents = ZMQ_EVENT_HANDSHAKE_SUCCEEDED | ZMQ_EVENT_DISCONNECTED | ZMQ_EVENT_HANDSHAKE_FAILED_AUTH |
                               ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL | ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL;

std::string new_monitor_address() {
  static std::atomic<unsigned long> count{0};
  return "inproc://sprout-dealer-monitor-" + std::to_string(++count);
}
}  // namespace

Dealer::Dealer(zmq::context_t& context, const std::string& endpoint, const ClientCurve* curve, bool watch_connection)
    : socket_(context, zmq::socket_type::dealer) {
  socket_.set(zmq::sockopt::linger, 0);
  if (watch_connection) {
    const std::string monitor = new_monitor_address();
    if (zmq_socket_monitor(socket_.handle(), monitor.c_str(), kWatchedEvents) != 0) throw zmq::error_t();
    events_.emplace(context, zmq::socket_type::pair);
    events_->set(zmq::sockopt::linger, 0);
    events_->connect(monitor);
  }
  if (curve) {
    socket_.set(zmq::sockopt::curve_serverkey, curve->server_public_key);
    socket_.set(zmq::sockopt::curve_publickey, curve->keys.public_key);
    socket_.set(zmq::sockopt::curve_secretkey, curve->keys.secret_key);
  }
  socket_.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(protocol::kMaxMessageBytes));
  socket_.connect(endpoint);
}

std::optional<protocol::Message> Dealer::receive(std::chrono::milliseconds timeout) {
  zmq::message_t frame;
  if (!receive_first(socket_, frame, timeout)) return std::nullopt;
  while (socket_.get(zmq::sockopt::rcvmore)) {  // drain a malformed multipart message
    zmq::message_t rest;
    (void)socket_.recv(rest, zmq::recv_flags::none);
  }
  return protocol::decode(frame.to_string_view());
}

Dealer::~Dealer() {
  if (events_) zmq_socket_monitor(socket_.handle(), nullptr, 0);
}

bool Dealer::send(const nlohmann::json& message) {
  const std::string text = protocol::encode(message);
  return socket_.send(zmq::buffer(text), zmq::send_flags::dontwait).has_value();
}

std::optional<ConnectionEvent> Dealer::next_event() {
  while (events_) {
    zmq::message_t head;
    if (!events_->recv(head, zmq::recv_flags::dontwait)) return std::nullopt;
    while (events_->get(zmq::sockopt::rcvmore)) {  // the endpoint's address
      zmq::message_t rest;
      (void)events_->recv(rest, zmq::recv_flags::none);
    }
    std::uint16_t event = 0;
    if (head.size() < sizeof event) continue;
    std::memcpy(&event, head.data(), sizeof event);
    switch (event) {
      case ZMQ_EVENT_HANDSHAKE_SUCCEEDED: ever_connected_ = true; return ConnectionEvent::connected;
      case ZMQ_EVENT_DISCONNECTED: return ConnectionEvent::disconnected;
      case ZMQ_EVENT_HANDSHAKE_FAILED_AUTH: return ConnectionEvent::refused_key;
      default: return ConnectionEvent::refused_handshake;
    }
  }
  return std::nullopt;
}

std::optional<protocol::Message> request(zmq::context_t& context, const std::string& endpoint, nlohmann::json req,
                                         std::chrono::milliseconds timeout, const ClientCurve* curve,
                                         std::chrono::milliseconds connect_timeout) {
  std::random_device rd;
  const std::string id = std::to_string(rd()) + "-" + std::to_string(rd());
  req["request_id"] = id;
  Dealer dealer(context, endpoint, curve, /*watch_connection=*/true);
  dealer.send(req);
  const auto start = std::chrono::steady_clock::now();
  const auto deadline = start + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return std::nullopt;
    auto reply = dealer.receive(std::min(left, std::chrono::milliseconds(100)));
    if (reply && reply->body.value("request_id", "") == id) return reply;
    // A refused handshake is an error at once, with its likely cause, instead of a timeout.
    const auto event = dealer.next_event();
    if (event && event != ConnectionEvent::connected && !dealer.ever_connected())
      throw util::Error(refusal_cause(*event, curve != nullptr), {endpoint, "", "", ""});
    if (!dealer.ever_connected() && std::chrono::steady_clock::now() - start >= connect_timeout)
      throw util::Error("no coordinator accepted the connection within " +
                            std::to_string(connect_timeout.count() / 1000.0).substr(0, 4) + " s",
                        {endpoint, "", "", "a running `sprout serve` there (--timeout for a slow link)"});
  }
}

}  // namespace sprout::channel
