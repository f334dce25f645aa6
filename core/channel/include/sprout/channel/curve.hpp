#pragma once
// ZeroMQ CURVE for the coordinator's socket: key pairs and key files, and a ZAP handler that admits only
// authorised public keys. libzmq without a ZAP handler admits every CURVE client that knows the server's public
// key, so the coordinator always runs one when CURVE is on.
#include <atomic>
#include <set>
#include <string>
#include <thread>

#include <zmq.hpp>

namespace sprout::channel {

// A CURVE key pair, each key as 40 Z85 characters.
struct KeyPair {
  std::string public_key;
  std::string secret_key;
};

KeyPair generate_key_pair();
// The public key of a Z85 secret key; throws util::InputError when it is not one.
std::string public_key_of(const std::string& secret_key);

// Writes PREFIX.key (the secret key, mode 0600) and PREFIX.pub (the public key), each with a comment line.
// Refuses to overwrite unless `force`. Throws util::InputError naming the file.
void write_key_files(const std::string& prefix, const KeyPair& keys, bool force);
// A key file: '#' comment lines, then one Z85 key of 40 characters. Throws util::InputError naming the file
// (missing, unreadable, or no valid key in it).
std::string read_key_file(const std::string& path);
// A secret key file, read as above. Throws util::InputError when it is a public key file (named *.pub, or with
// keygen's "public key" comment); logs a warning when users other than its owner may read it.
std::string read_secret_key_file(const std::string& path);
// The public keys of every *.pub file in `dir` (at least one). Throws util::InputError naming the file.
std::set<std::string> read_authorized_keys(const std::string& dir);

// The coordinator's side: its secret key and the public keys it admits.
struct ServerCurve {
  std::string secret_key;
  std::set<std::string> authorized;
};
// A worker's or client's side: the coordinator's public key and its own key pair.
struct ClientCurve {
  std::string server_public_key;
  KeyPair keys;
};

// The coordinator's CURVE from its secret key file and a directory of authorised *.pub files; the client's from
// the coordinator's public key file and its own secret key file (its public key is derived). Throw
// util::InputError naming the file.
ServerCurve load_server_curve(const std::string& secret_file, const std::string& authorized_dir);
ClientCurve load_client_curve(const std::string& server_public_file, const std::string& secret_file);

// Serves ZAP (inproc://zeromq.zap.01) on `context` in a thread of its own until destroyed: a CURVE handshake
// whose client key is in `authorized` is admitted; every other request (another key, another mechanism) is
// denied. Create it before binding the socket it guards.
class ZapHandler {
 public:
  ZapHandler(zmq::context_t& context, std::set<std::string> authorized);
  ~ZapHandler();
  ZapHandler(const ZapHandler&) = delete;
  ZapHandler& operator=(const ZapHandler&) = delete;
  // Handshakes denied so far (for logs and tests).
  long denied() const { return denied_.load(); }

 private:
  void serve();
  zmq::socket_t socket_;
  std::set<std::string> authorized_;
  std::atomic<bool> stop_{false};
  std::atomic<long> denied_{0};
  std::thread thread_;
};

}  // namespace sprout::channel
