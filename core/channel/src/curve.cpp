#include "sprout/channel/curve.hpp"

#include <sys/stat.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <vector>

#include <spdlog/spdlog.h>

#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"

namespace sprout::channel {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kZ85KeyLength = 40;

bool is_z85_key(const std::string& s) {
  if (s.size() != kZ85KeyLength) return false;
  std::uint8_t raw[32];
  return zmq_z85_decode(raw, s.c_str()) != nullptr;
}

}  // namespace

KeyPair generate_key_pair() {
  char pub[41], sec[41];
  if (zmq_curve_keypair(pub, sec) != 0) throw util::Error("zmq_curve_keypair failed: libzmq has no CURVE support");
  return {pub, sec};
}

std::string public_key_of(const std::string& secret_key) {
  char pub[41];
  if (!is_z85_key(secret_key) || zmq_curve_public(pub, secret_key.c_str()) != 0)
    throw util::InputError("not a CURVE secret key", {"", "", "", "40 Z85 characters"});
  return pub;
}

void write_key_files(const std::string& prefix, const KeyPair& keys, bool force) {
  const fs::path secret = prefix + ".key", pub = prefix + ".pub";
  for (const auto& p : {secret, pub})
    if (!force && fs::exists(p))
      throw util::InputError("the key file exists (--force replaces it)", {p.string(), "", "", "a new file"});
  util::write_file_atomically(
      secret, "# Sprout CURVE secret key (Z85). Keep it private: whoever has it is this party.\n" + keys.secret_key + "\n",
      /*owner_only=*/true);
  util::write_file_atomically(
      pub, "# Sprout CURVE public key (Z85). Give it to the coordinator's --authorized-keys directory.\n" +
               keys.public_key + "\n");
}

namespace {

struct KeyFile {
  std::string key;
  std::string comments;  // the comment lines before the key
};

KeyFile read_key_lines(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw util::InputError("the key file is a directory", {path, "", "", "a key file written by sprout keygen"});
  std::ifstream in(path);
  if (!in) throw util::InputError("cannot read the key file", {path, "", "", "a key file written by sprout keygen"});
  KeyFile file;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
    std::size_t start = 0;
    while (start < line.size() && std::isspace(static_cast<unsigned char>(line[start]))) ++start;
    line = line.substr(start);
    if (line.empty()) continue;
    if (line[0] == '#') {
      file.comments += line + "\n";
      continue;
    }
    if (!is_z85_key(line))
      throw util::InputError("not a CURVE key", {path, "line " + std::to_string(number), "", "40 Z85 characters"});
    file.key = line;
    return file;
  }
  throw util::InputError("no key in the file", {path, "", "", "a key file written by sprout keygen"});
}

// A secret key readable by others is no longer only this party's.
void warn_if_others_can_read(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && (st.st_mode & (S_IRGRP | S_IROTH)) != 0)
    spdlog::warn("{}: the secret key file is readable by other users (mode {:o}): chmod 600 it", path,
                 st.st_mode & 0777);
}

}  // namespace

std::string read_key_file(const std::string& path) { return read_key_lines(path).key; }

std::string read_secret_key_file(const std::string& path) {
  const KeyFile file = read_key_lines(path);
  // Both kinds are 40 Z85 characters: tell them apart by what sprout keygen wrote (the name and the comment).
  if (fs::path(path).extension() == ".pub" || file.comments.find("public key") != std::string::npos)
    throw util::InputError("a public key file given as a secret key",
                           {path, "", "", "the secret key file (PREFIX.key of sprout keygen, not PREFIX.pub)"});
  warn_if_others_can_read(path);
  return file.key;
}

std::set<std::string> read_authorized_keys(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw util::InputError("not a directory (--authorized-keys)", {dir, "", "", "a directory of *.pub key files"});
  std::set<std::string> keys;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".pub") continue;
    const KeyFile file = read_key_lines(entry.path().string());
    // A secret key renamed .pub would admit whoever holds its public half, and leaks the secret: refuse it.
    if (file.comments.find("secret key") != std::string::npos)
      throw util::InputError("a secret key file among the authorized keys (--authorized-keys)",
                             {entry.path().string(), "", "", "public key files only (PREFIX.pub of sprout keygen)"});
    keys.insert(file.key);
  }
  if (keys.empty())
    throw util::InputError("no public key in the directory (--authorized-keys)",
                           {dir, "", "", "at least one *.pub file written by sprout keygen"});
  return keys;
}

ServerCurve load_server_curve(const std::string& secret_file, const std::string& authorized_dir) {
  ServerCurve c{read_secret_key_file(secret_file), read_authorized_keys(authorized_dir)};
  (void)public_key_of(c.secret_key);
  return c;
}

ClientCurve load_client_curve(const std::string& server_public_file, const std::string& secret_file) {
  ClientCurve c;
  c.server_public_key = read_key_file(server_public_file);
  c.keys.secret_key = read_secret_key_file(secret_file);
  c.keys.public_key = public_key_of(c.keys.secret_key);
  return c;
}

ZapHandler::ZapHandler(zmq::context_t& context, std::set<std::string> authorized)
    : socket_(context, zmq::socket_type::rep), authorized_(std::move(authorized)) {
  socket_.set(zmq::sockopt::linger, 0);
  socket_.bind("inproc://zeromq.zap.01");
  thread_ = std::thread([this] { serve(); });
}

ZapHandler::~ZapHandler() {
  stop_ = true;
  thread_.join();
}

// ZAP 1.0 (RFC 27): request frames version, request id, domain, address, identity, mechanism, credentials...;
// reply frames version, request id, status code, status text, user id, metadata.
void ZapHandler::serve() {
  while (!stop_) {
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    if (zmq::poll(&item, 1, std::chrono::milliseconds(100)) == 0) continue;
    std::vector<zmq::message_t> frames;
    do {
      zmq::message_t part;
      if (!socket_.recv(part, zmq::recv_flags::none)) break;
      frames.push_back(std::move(part));
    } while (socket_.get(zmq::sockopt::rcvmore));
    const std::string request_id = frames.size() > 1 ? frames[1].to_string() : "";
    bool ok = false;
    std::string key;
    if (frames.size() >= 7 && frames[0].to_string() == "1.0" && frames[5].to_string() == "CURVE" &&
        frames[6].size() == 32) {
      char z85[41];
      zmq_z85_encode(z85, static_cast<const std::uint8_t*>(frames[6].data()), 32);
      key = z85;
      ok = authorized_.count(key) > 0;
    }
    if (!ok) {
      ++denied_;
      spdlog::warn("denied a connection from {} ({}{})", frames.size() > 3 ? frames[3].to_string() : "?",
                   frames.size() > 5 ? frames[5].to_string() : "?", key.empty() ? "" : " key " + key);
    }
    const std::string code = ok ? "200" : "400", text = ok ? "OK" : "not an authorised key";
    socket_.send(zmq::buffer(std::string("1.0")), zmq::send_flags::sndmore);
    socket_.send(zmq::buffer(request_id), zmq::send_flags::sndmore);
    socket_.send(zmq::buffer(code), zmq::send_flags::sndmore);
    socket_.send(zmq::buffer(text), zmq::send_flags::sndmore);
    socket_.send(zmq::buffer(ok ? key : std::string()), zmq::send_flags::sndmore);
    socket_.send(zmq::buffer(std::string()), zmq::send_flags::none);
  }
}

}  // namespace sprout::channel
