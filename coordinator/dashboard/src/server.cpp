#include "sprout/dashboard/server.hpp"

#include <arpa/inet.h>

#include <sys/random.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>
#include <sys/stat.h>

#include <cstdio>
#include <functional>
#include <thread>
#include <mutex>
#include <deque>
#include <condition_variable>
#include <filesystem>

#include <httplib.h>
#include <spdlog/spdlog.h>

#include "sprout/dashboard/api.hpp"
#include "sprout/dashboard/assets.hpp"
#include "sprout/store/database.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"

namespace sprout::dashboard {
namespace {

constexpr const char* kCookie = "sprout_token";
constexpr const char* kDefaultDygraphs = "/usr/share/javascript/dygraphs";
// The page may run its own script and style and nothing else: data shown as markup could not run even if a
// rendering bug let it through.
constexpr const char* kPolicy =
    "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; object-src 'none'; "
    "base-uri 'none'; frame-ancestors 'none'; form-action 'none'";

bool constant_time_equal(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

std::string cookie_value(const std::string& header, const std::string& name) {
  std::size_t at = 0;
  while (at < header.size()) {
    while (at < header.size() && (header[at] == ' ' || header[at] == ';')) ++at;
    const std::size_t end = std::min(header.find(';', at), header.size());
    const std::string pair = header.substr(at, end - at);
    if (pair.compare(0, name.size() + 1, name + "=") == 0) return pair.substr(name.size() + 1);
    at = end;
  }
  return "";
}

std::string random_token() {
  unsigned char bytes[32];
  std::size_t got = 0;
  while (got < sizeof bytes) {
    const ssize_t n = ::getrandom(bytes + got, sizeof bytes - got, 0);
    if (n < 0) throw util::Error("cannot draw random bytes for the dashboard's token (getrandom)");
    got += static_cast<std::size_t>(n);
  }
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned char b : bytes) {
    out += hex[b >> 4];
    out += hex[b & 15];
  }
  return out;
}

// The name in a Host header: "[::1]:8080" -> "::1", "localhost:8080" -> "localhost"; "" when it is no name with an
// optional port ("[::1].evil.com").
std::string host_name(const std::string& header) {
  if (!header.empty() && header[0] == '[') {
    const std::size_t close = header.find(']');
    if (close == std::string::npos || (close + 1 < header.size() && header[close + 1] != ':')) return "";
    return header.substr(1, close - 1);
  }
  return header.substr(0, header.rfind(':'));
}

// The dashboard's threads yield to the broker's: on a busy machine a page waits, a worker's lease does not. Linux
// keeps a nice value per thread.
void lower_priority() {
  thread_local bool lowered = false;
  if (lowered) return;
  lowered = true;
  (void)::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 10);
}

// cpp-httplib answers "Accept-Encoding: br" with Brotli at its fixed quality 11: half a second of CPU for the 240 KB
// workers page of a thousand workers, against a few milliseconds for gzip. The request is httplib's own non-const
// object, handed to the pre-routing handler as const; the rewrite leaves it as if the browser offered gzip only.
void offer_gzip_only(const httplib::Request& req) {
  auto& headers = const_cast<httplib::Request&>(req).headers;
  const auto it = headers.find("Accept-Encoding");
  if (it == headers.end()) return;
  if (it->second.find("gzip") != std::string::npos) it->second = "gzip";
  else headers.erase(it);
}

// The connections' threads (ServerOptions::max_connections): a connection waits only when that many are served.
class ConnectionThreads : public httplib::TaskQueue {
 public:
  explicit ConnectionThreads(std::size_t max) : max_(max) {}
  void enqueue(std::function<void()> fn) override {
    std::lock_guard lock(mutex_);
    queue_.push_back(std::move(fn));
    if (queue_.size() <= idle_) return cond_.notify_one();
    if (threads_.size() < max_) threads_.emplace_back([this] { serve(); });
  }
  void shutdown() override {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    cond_.notify_all();
    for (auto& t : threads_) t.join();
  }

 private:
  void serve() {
    lower_priority();
    std::unique_lock lock(mutex_);
    for (;;) {
      ++idle_;
      cond_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      --idle_;
      if (queue_.empty()) return;  // stopping, and nothing left to serve
      std::function<void()> fn = std::move(queue_.front());
      queue_.pop_front();
      lock.unlock();
      fn();  // one connection, its keep-alive requests included; closes the socket
      lock.lock();
    }
  }

  const std::size_t max_;
  std::mutex mutex_;
  std::condition_variable cond_;
  std::deque<std::function<void()>> queue_;
  std::vector<std::thread> threads_;
  std::size_t idle_ = 0;
  bool stop_ = false;
};

void send_json(httplib::Response& res, int status, const nlohmann::json& body) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(body.dump(), "application/json");
}

using ApiHandler = std::function<void(const httplib::Request&, const Params&, httplib::Response&)>;

// An API route: its parameters (the token left out), answered at a lowered priority, its errors as JSON.
void api_route(httplib::Server& http, const std::string& pattern, ApiHandler handler) {
  http.Get(pattern, [handler = std::move(handler)](const httplib::Request& req, httplib::Response& res) {
    Params params;
    for (const auto& [key, value] : req.params)
      if (key != "token") params.emplace(key, value);
    lower_priority();
    try {
      handler(req, params, res);
    } catch (const ApiError& e) {
      // A bad request is the client's to read; a failure of the server's own (a render that failed) is also logged.
      if (e.status() >= 500) spdlog::warn("dashboard: {}: {}", req.path, e.what());
      send_json(res, e.status(), {{"error", e.what()}});
    } catch (const std::exception& e) {
      spdlog::warn("dashboard: {}: {}", req.path, e.what());
      send_json(res, 500, {{"error", e.what()}});
    }
  });
}

}  // namespace

std::pair<std::string, int> parse_address(const std::string& address, const std::string& option) {
  const auto bad = [&] {
    return util::InputError("bad address", {"", option, address, "HOST:PORT, e.g. 127.0.0.1:8080 (port 0: any free one)"});
  };
  const std::size_t colon = address.rfind(':');
  if (colon == std::string::npos) throw bad();
  std::string host = address.substr(0, colon);
  const std::string port_text = address.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  if (host.empty()) host = "127.0.0.1";
  if (port_text.empty() || port_text.size() > 5 ||
      port_text.find_first_not_of("0123456789") != std::string::npos || std::stoi(port_text) > 65535)
    throw bad();
  return {host, std::stoi(port_text)};
}

bool is_loopback(const std::string& host) {
  if (host == "localhost" || host == "::1") return true;
  // An IPv4 address of 127.0.0.0/8 exactly (a name such as 127.0.0.1.evil.com is not one: DNS rebinding).
  in_addr a{};
  return ::inet_pton(AF_INET, host.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
}

std::string load_or_create_token(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (!S_ISREG(st.st_mode)) throw util::InputError("not a regular file", {path, "", "", "the dashboard's token file"});
    if (st.st_mode & (S_IRWXG | S_IRWXO))
      throw util::InputError("the token file is readable by others", {path, "", "", "mode 0600 (chmod 600 FILE)"});
    std::string token = util::read_text_file(path, "the dashboard's token file");
    while (!token.empty() && (token.back() == '\n' || token.back() == '\r' || token.back() == ' ')) token.pop_back();
    if (token.size() < 16 || token.find_first_of(" \t\r\n;,=") != std::string::npos)
      throw util::InputError("no usable token in the file", {path, "", "", "one line of at least 16 characters"});
    return token;
  }
  std::string token = random_token();
  util::write_file_atomically(path, token + "\n", /*owner_only=*/true);
  return token;
}

Server::Server(std::shared_ptr<Api> api, ServerOptions options)
    : api_(std::move(api)), options_(std::move(options)), http_(std::make_unique<httplib::Server>()) {
  auto [host, port] = parse_address(options_.address, "--http");
  host_ = host;
  const bool loopback = is_loopback(host_);
  token_file_ = !options_.token_file.empty() ? options_.token_file : (loopback || options_.insecure ? "" : options_.default_token_file);
  if (!token_file_.empty()) token_ = load_or_create_token(token_file_);
  if (!loopback && token_.empty() && !options_.insecure)
    throw util::InputError("a dashboard off loopback needs an access token",
                           {"", "--http", options_.address, "a loopback address, --http-token-file FILE or --insecure"});
  if (options_.dygraphs_dir.empty()) options_.dygraphs_dir = kDefaultDygraphs;
  route();
  http_->new_task_queue = [max = options_.max_connections] { return new ConnectionThreads(static_cast<std::size_t>(max)); };
  http_->set_payload_max_length(4096);
  http_->set_read_timeout(10);
  http_->set_keep_alive_timeout(5);
  http_->set_write_timeout(10);
  http_->set_keep_alive_max_count(1000);
  // httplib's default also sets SO_REUSEPORT, under which a second dashboard on a port in use binds silently and
  // the kernel splits the connections between the two: keep only SO_REUSEADDR (a restart may reuse the port).
  http_->set_socket_options([](socket_t sock) {
    const int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  port_ = port == 0 ? http_->bind_to_any_port(host_) : (http_->bind_to_port(host_, port) ? port : -1);
  if (port_ <= 0)
    throw util::InputError("cannot listen there (in use, or not an address of this machine)",
                           {"", "--http", options_.address, "a free port on an address of this machine"});
  thread_ = std::thread([this] { http_->listen_after_bind(); });
}

Server::~Server() {
  http_->stop();
  if (thread_.joinable()) thread_.join();
}

std::string Server::url() const {
  const std::string host = host_.find(':') != std::string::npos ? "[" + host_ + "]" : host_;
  return "http://" + host + ":" + std::to_string(port_) + "/" + (token_.empty() ? "" : "?token=" + token_);
}

bool Server::authorized(const std::string& cookie, const std::string& authorization,
                        const std::string& token_param) const {
  if (token_.empty()) return true;
  const std::string bearer = authorization.rfind("Bearer ", 0) == 0 ? authorization.substr(7) : "";
  return constant_time_equal(cookie_value(cookie, kCookie), token_) || constant_time_equal(bearer, token_) ||
         constant_time_equal(token_param, token_);
}

void Server::route() {
  http_->set_default_headers({{"Content-Security-Policy", kPolicy},
                              {"X-Content-Type-Options", "nosniff"},
                              {"X-Frame-Options", "DENY"},
                              {"Referrer-Policy", "no-referrer"}});
  const bool loopback_only = token_.empty();
  http_->set_pre_routing_handler([this, loopback_only](const httplib::Request& req, httplib::Response& res) {
    using R = httplib::Server::HandlerResponse;
    offer_gzip_only(req);
    if (req.method != "GET" && req.method != "HEAD") {
      res.set_header("Allow", "GET, HEAD");
      send_json(res, 405, {{"error", "the dashboard is read-only: GET only"}});
      return R::Handled;
    }
    // Without a token only the machine's own users can reach a loopback address, but a web page they visit could
    // still have its browser ask one under another name (DNS rebinding): only local names are answered.
    if (loopback_only) {
      const std::string name = host_name(req.get_header_value("Host"));
      if (!(is_loopback(name) || name == host_)) {
        send_json(res, 403, {{"error", "unexpected Host header: open the dashboard by its loopback address"}});
        return R::Handled;
      }
    }
    const std::string param = req.has_param("token") ? req.get_param_value("token") : "";
    if (!authorized(req.get_header_value("Cookie"), req.get_header_value("Authorization"), param)) {
      if (req.path.rfind("/api/", 0) == 0) {
        send_json(res, 401, {{"error", "this dashboard needs its access token: open the URL that sprout printed"}});
      } else {
        res.status = 401;
        res.set_content("This dashboard needs its access token: open the URL that sprout printed.\n", "text/plain");
      }
      return R::Handled;
    }
    if (!param.empty() && req.path == "/") {
      // The token leaves the address bar (and the history) for an HttpOnly cookie that scripts cannot read.
      res.set_header("Set-Cookie", std::string(kCookie) + "=" + token_ + "; HttpOnly; SameSite=Strict; Path=/");
      res.set_redirect("/", 303);
      return R::Handled;
    }
    return R::Unhandled;
  });
  for (const Asset& asset : web_assets()) {
    http_->Get(asset.route, [&asset](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-cache");
      res.set_content(asset.body.data(), asset.body.size(), asset.type);
    });
  }
  http_->Get("/lib/(dygraph\\.min\\.(js|css))", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string name = req.matches[1];
    const std::string path = options_.dygraphs_dir + "/" + name;
    std::string body;
    try {
      body = util::read_text_file(path, "dygraphs");
    } catch (const util::Error&) {
      res.status = 404;
      res.set_content("missing " + path + ": install Debian's libjs-dygraphs\n", "text/plain");
      return;
    }
    res.set_header("Cache-Control", "max-age=3600");
    res.set_content(body, name.ends_with(".js") ? "text/javascript" : "text/css");
  });
  // A figure's CSV, SVG or PNG (API.md): saved under the name `sprout figure` gives the file.
  api_route(*http_, "/api/figure\\.([a-z]+)", [this](const auto& req, const Params& params, auto& res) {
    const Download file = api_->figure_file(req.matches[1], params);
    res.set_header("Cache-Control", "no-store");
    res.set_header("Content-Disposition", "attachment; filename=\"" + file.filename + "\"");
    res.set_content(file.body, file.type);
  });
  // The worker the gait strip runs inherits the lowered priority.
  api_route(*http_, "/api/job/gait\\.svg", [this](const auto&, const Params& params, auto& res) {
    res.set_header("Cache-Control", "no-cache");
    res.set_content(api_->gait_svg(params), "image/svg+xml");
  });
  api_route(*http_, "/api/([a-z]+)", [this](const auto& req, const Params& params, auto& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(api_->answer(req.matches[1], params), "application/json");
  });
  http_->set_error_handler([](const httplib::Request&, httplib::Response& res) {
    if (res.body.empty()) res.set_content("not found\n", "text/plain");
  });
}

}  // namespace sprout::dashboard
