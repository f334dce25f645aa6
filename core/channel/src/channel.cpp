#include "sprout/channel/channel.hpp"

#include <algorithm>
#include <random>

#include "sprout/util/error.hpp"

namespace sprout::channel {

bool is_local_endpoint(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return true;
  if (endpoint.rfind("tcp://", 0) != 0) return false;
  const std::string host = endpoint.substr(6, endpoint.rfind(':') - 6);
  return host == "localhost" || host == "[::1]" || host.rfind("127.", 0) == 0;
}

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
  socket_.bind(endpoint);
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

Dealer::Dealer(zmq::context_t& context, const std::string& endpoint, const ClientCurve* curve)
    : socket_(context, zmq::socket_type::dealer) {
  socket_.set(zmq::sockopt::linger, 0);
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

void Dealer::send(const nlohmann::json& message) {
  const std::string text = protocol::encode(message);
  (void)socket_.send(zmq::buffer(text), zmq::send_flags::none);
}

std::optional<protocol::Message> request(zmq::context_t& context, const std::string& endpoint, nlohmann::json req,
                                         std::chrono::milliseconds timeout, const ClientCurve* curve) {
  std::random_device rd;
  const std::string id = std::to_string(rd()) + "-" + std::to_string(rd());
  req["request_id"] = id;
  Dealer dealer(context, endpoint, curve);
  // A refused handshake (a key the coordinator does not admit, or CURVE on one side only) is silent on the socket
  // itself, which just retries: watch its events so that it is an error at once instead of a timeout.
  std::optional<zmq::socket_t> events;
  {
    const std::string monitor = "inproc://sprout-request-monitor-" + id;
    if (zmq_socket_monitor(dealer.socket().handle(), monitor.c_str(),
                           ZMQ_EVENT_HANDSHAKE_FAILED_AUTH | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL) == 0) {
      events.emplace(context, zmq::socket_type::pair);
      events->connect(monitor);
    }
  }
  dealer.send(req);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return std::nullopt;
    auto reply = dealer.receive(std::min(left, std::chrono::milliseconds(100)));
    if (reply && reply->body.value("request_id", "") == id) return reply;
    zmq::message_t event;
    if (events && events->recv(event, zmq::recv_flags::dontwait))
      throw util::Error(curve ? "the coordinator refused this client's CURVE key"
                              : "the handshake failed: the coordinator may require CURVE (--curve-server-key and "
                                "--curve-secret)",
                        {endpoint, "", "", "this client's public key in the coordinator's --authorized-keys "
                                           "directory, and the coordinator's public key as --curve-server-key"});
  }
}

}  // namespace sprout::channel
