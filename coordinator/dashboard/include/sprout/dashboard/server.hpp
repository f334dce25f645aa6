#pragma once
// The dashboard's HTTP server: the page (web/, built in), Debian's dygraphs, and the JSON API (api.hpp), on a
// thread pool of its own beside whatever else the process does. Read-only: GET and HEAD only, no SQL from the
// request. Loopback by default; a non-loopback address needs an access token (generated into a mode-0600 file) or
// `insecure`. Every answer carries a Content-Security-Policy that lets the page run only its own script.
#include <memory>
#include <string>
#include <thread>

namespace httplib {
class Server;
}

namespace sprout::dashboard {

class Api;

struct ServerOptions {
  std::string address = "127.0.0.1:8080";  // HOST:PORT (port 0: a free one); ":PORT" is loopback
  // The access token's file: read, or created with a new token (mode 0600). Empty: a token only off loopback,
  // in `default_token_file`.
  std::string token_file;
  std::string default_token_file;
  bool insecure = false;  // off loopback without a token
  // Connections served at once, each on a thread of its own (started as needed and kept); more wait their turn.
  // cpp-httplib's own pool serves as many as it has threads, so 4 clients trickling their headers (slowloris)
  // left it answering nothing.
  int max_connections = 64;
  std::string dygraphs_dir;  // Debian's libjs-dygraphs (default: /usr/share/javascript/dygraphs)
};

// "HOST:PORT" split; throws util::InputError naming `option` when it is not one.
std::pair<std::string, int> parse_address(const std::string& address, const std::string& option);
bool is_loopback(const std::string& host);

// The token in `path`, or a new random one written there (mode 0600, atomically). Throws util::InputError when the
// file is readable by others or holds no token.
std::string load_or_create_token(const std::string& path);

class Server {
 public:
  // Binds and starts serving. Throws util::InputError for a bad address, a busy port, or a non-loopback address
  // without a token or `insecure`.
  Server(std::shared_ptr<Api> api, ServerOptions options);
  ~Server();  // stops serving and joins
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // The URL to open: http://HOST:PORT/, with ?token=... when a token is needed.
  std::string url() const;
  int port() const { return port_; }
  const std::string& token_file() const { return token_file_; }

 private:
  void route();
  bool authorized(const std::string& cookie, const std::string& authorization, const std::string& token_param) const;

  std::shared_ptr<Api> api_;
  ServerOptions options_;
  std::unique_ptr<httplib::Server> http_;
  std::string host_, token_, token_file_;
  int port_ = 0;
  std::thread thread_;
};

}  // namespace sprout::dashboard
