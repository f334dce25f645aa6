// `sprout dashboard --db FILE [--http ADDR]`: the web dashboard of a database with no coordinator (a finished sweep,
// a copy from the cluster); and the --http options that `serve` and `run` share.
#include <cstdio>
#include <thread>

#include "commands.hpp"
#include "dashboard_options.hpp"
#include "query_common.hpp"
#include "sprout/dashboard/api.hpp"
#include "sprout/status/status.hpp"
#include "sprout/util/log.hpp"

namespace sprout::cli {

void add_http_options(CLI::App* cmd, HttpOptions& o) {
  cmd->add_option("--http", o.address,
                  "serve the web dashboard at HOST:PORT (loopback unless a token or --insecure; port 0: any free one)");
  cmd->add_option("--http-token-file", o.token_file,
                  "the dashboard's access token: read from FILE, or made there (mode 0600) when missing");
}

std::unique_ptr<dashboard::Server> start_dashboard(const std::string& db, std::shared_ptr<const status::LiveBoard> board,
                                                   const HttpOptions& o, bool insecure) {
  if (o.address.empty()) return nullptr;
  dashboard::ServerOptions options;
  options.address = o.address;
  options.token_file = o.token_file;
  options.default_token_file = db + ".http-token";
  options.insecure = insecure;
  auto server = std::make_unique<dashboard::Server>(std::make_shared<dashboard::Api>(db, std::move(board)), options);
  std::printf("sprout: dashboard at %s\n", server->url().c_str());
  if (!server->token_file().empty()) std::printf("sprout: its access token is in %s\n", server->token_file().c_str());
  std::fflush(stdout);
  return server;
}

void register_dashboard_command(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("dashboard", "the web dashboard of a database, without a coordinator (read-only)");
  auto db = std::make_shared<std::string>();
  auto http = std::make_shared<HttpOptions>();
  auto insecure = std::make_shared<bool>(false);
  cmd->add_option("--db", *db, "the database")->required();
  add_http_options(cmd, *http);
  http->address = "127.0.0.1:8080";
  cmd->add_flag("--insecure", *insecure, "off loopback without an access token");
  cmd->callback([&action, db, http, insecure] {
    action = [db, http, insecure] {
      util::setup_logging("info");
      (void)open_for_query(*db);  // a missing or foreign file is bad input, named
      install_stop_handlers();
      const auto server = start_dashboard(*db, nullptr, *http, *insecure);
      while (!stop_flag()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      return kExitOk;
    };
  });
}

}  // namespace sprout::cli
