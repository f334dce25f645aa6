#pragma once
// The dashboard's options, shared by `sprout serve`, `sprout run` and `sprout dashboard` (dashboard_command.cpp).
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "sprout/dashboard/server.hpp"
#include "sprout/status/status.hpp"

namespace sprout::cli {

struct HttpOptions {
  std::string address;     // --http ADDR; empty: no dashboard
  std::string token_file;  // --http-token-file FILE
};

// Adds --http and --http-token-file to `cmd`.
void add_http_options(CLI::App* cmd, HttpOptions& o);

// Serves the dashboard of `db` when --http was given (nullptr otherwise) and prints the URL to open. `board` is the
// running broker's (nullptr: no coordinator). Off loopback a token is made in DB.http-token unless `insecure`.
std::unique_ptr<dashboard::Server> start_dashboard(const std::string& db, std::shared_ptr<const status::LiveBoard> board,
                                                   const HttpOptions& o, bool insecure);

}  // namespace sprout::cli
