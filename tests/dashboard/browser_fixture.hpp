#pragma once
// A real browser for the dashboard's tests: Debian's headless Chromium driven through ChromeDriver's WebDriver
// protocol (W3C, JSON over HTTP on loopback). ChromeDriver runs in a process group of its own with the browsers it
// starts, and a watchdog process kills that group when this process ends, however it ends (even by SIGKILL: the
// watchdog sees its pipe from this process close).
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>
#include <httplib.h>
#include <nlohmann/json.hpp>

extern char** environ;

namespace sprout::browser_test {

inline constexpr const char* kChromium = "/usr/bin/chromium";
inline constexpr const char* kChromeDriver = "/usr/bin/chromedriver";

inline bool browser_available() { return ::access(kChromium, X_OK) == 0 && ::access(kChromeDriver, X_OK) == 0; }

// A loopback port free now (bound, read, closed).
inline int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  socklen_t size = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &size);
  ::close(fd);
  return ntohs(addr.sin_port);
}

inline std::string base64_decode(const std::string& text) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  int bits = 0, buffer = 0;
  for (char c : text) {
    const int v = value(c);
    if (v < 0) continue;
    buffer = (buffer << 6) | v;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((buffer >> bits) & 0xff);
    }
  }
  return out;
}

class Browser {
 public:
  explicit Browser(int width = 1280, int height = 900) : port_(free_port()), http_("127.0.0.1", port_) {
    const std::string port_arg = "--port=" + std::to_string(port_);
    std::vector<std::string> args = {kChromeDriver, port_arg, "--log-level=SEVERE"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attr, 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
    const int spawned = posix_spawn(&pid_, kChromeDriver, &actions, &attr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
    if (spawned != 0) throw std::runtime_error("cannot start chromedriver");
    start_watchdog();
    http_.set_read_timeout(60);
    for (int i = 0; i < 100 && !http_.Get("/status"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const nlohmann::json caps = {
        {"capabilities",
         {{"alwaysMatch",
           {{"browserName", "chrome"},
            {"goog:chromeOptions",
             {{"binary", kChromium},
              {"args", {"--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                        "--hide-scrollbars", "--window-size=" + std::to_string(width) + "," + std::to_string(height)}}}}}}}}};
    session_ = call("POST", "/session", caps)["sessionId"];
  }

  ~Browser() {
    if (!session_.empty()) http_.Delete(("/session/" + session_).c_str());
    ::close(watchdog_pipe_);  // the watchdog kills the group: chromedriver and every browser it started
    ::waitpid(watchdog_, nullptr, 0);
    ::kill(-pid_, SIGKILL);   // in case there was no watchdog
    ::waitpid(pid_, nullptr, 0);  // the group's leader is reaped last, so its group id cannot be reused before
  }
  Browser(const Browser&) = delete;
  Browser& operator=(const Browser&) = delete;

  void go(const std::string& url) { call("POST", at("/url"), {{"url", url}}); }

  // Runs `script` (a function body: `return ...;`) in the page and returns its value.
  nlohmann::json run(const std::string& script) {
    return call("POST", at("/execute/sync"), {{"script", script}, {"args", nlohmann::json::array()}});
  }

  // Polls `condition` (a JavaScript expression) until it is true.
  bool wait_for(const std::string& condition, std::chrono::milliseconds timeout = std::chrono::seconds(20)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    do {
      if (run("return !!(" + condition + ");") == true) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    } while (std::chrono::steady_clock::now() < deadline);
    return false;
  }

  void screenshot(const std::string& png) {
    std::ofstream(png, std::ios::binary) << base64_decode(call("GET", at("/screenshot"), nullptr).get<std::string>());
  }

 private:
  std::string at(const std::string& path) const { return "/session/" + session_ + path; }

  nlohmann::json call(const std::string& method, const std::string& path, const nlohmann::json& body) {
    auto res = method == "GET" ? http_.Get(path.c_str())
                               : http_.Post(path.c_str(), body.dump(), "application/json");
    if (!res) throw std::runtime_error("no answer from chromedriver to " + method + " " + path);
    const auto reply = nlohmann::json::parse(res->body, nullptr, false);
    if (res->status != 200 || reply.is_discarded() || !reply.contains("value"))
      throw std::runtime_error("chromedriver " + method + " " + path + ": " + res->body.substr(0, 500));
    return reply["value"];
  }

  // Forks the watchdog: it blocks reading a pipe whose only writer is this process (close-on-exec, so no child
  // holds it), and kills chromedriver's process group at end of file. Only async-signal-safe calls after the fork.
  void start_watchdog() {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) return;
    const pid_t group = pid_;
    watchdog_ = ::fork();
    if (watchdog_ == 0) {
      // In chromedriver's group, not the test's: a kill of the test's whole group leaves it to do its work.
      ::setpgid(0, group);
      ::close(fds[1]);
      char byte;
      while (::read(fds[0], &byte, 1) > 0) {
      }
      ::kill(-group, SIGKILL);
      ::_exit(0);
    }
    ::close(fds[0]);
    watchdog_pipe_ = fds[1];
  }

  int port_;
  pid_t pid_ = -1, watchdog_ = -1;
  int watchdog_pipe_ = -1;
  httplib::Client http_;
  std::string session_;
};

// The page has drawn its data: index.html's scripts set the body's data-ready.
inline bool page_ready(Browser& b) { return b.wait_for("document.body.dataset.ready === '1'"); }

// NAME.png into the folder $SPROUT_SCREENSHOTS names, when it is set (docs/dashboard's screenshots).
inline void maybe_screenshot(Browser& b, const std::string& name) {
  if (const char* dir = std::getenv("SPROUT_SCREENSHOTS")) b.screenshot(std::string(dir) + "/" + name + ".png");
}

}  // namespace sprout::browser_test

// Returns from the test case, with a warning, on a machine without Debian's chromium and chromium-driver.
#define SPROUT_SKIP_WITHOUT_BROWSER()                                                                     \
  do {                                                                                                    \
    if (!::sprout::browser_test::browser_available()) {                                                   \
      WARN("skipped: no /usr/bin/chromium and /usr/bin/chromedriver (Debian's chromium, chromium-driver)"); \
      return;                                                                                             \
    }                                                                                                     \
  } while (false)

