#pragma once
// Running the `sprout` CLI as a process to the end, with stdout and stderr kept apart, and reading its output.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "cluster_fixture.hpp"

namespace sprout::cluster_test {

struct Output {
  int code = -1;
  std::string out, err;
};

// Runs the sprout CLI with `args` to the end; stdout and stderr are kept apart.
inline Output cli(const Cluster& dir, const std::vector<std::string>& args) {
  static int runs = 0;
  const std::string tag = std::to_string(++runs);
  const std::string out = dir.file("cli-" + tag + ".out"), err = dir.file("cli-" + tag + ".err");
  std::vector<std::string> argv = {SPROUT_CLI_EXE};
  argv.insert(argv.end(), args.begin(), args.end());
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> raw;
  for (auto& a : argv) raw.push_back(a.data());
  raw.push_back(nullptr);
  pid_t pid = -1;
  Output o;
  if (posix_spawn(&pid, argv[0].c_str(), &actions, nullptr, raw.data(), environ) == 0) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    o.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  posix_spawn_file_actions_destroy(&actions);
  o.out = slurp(out);
  o.err = slurp(err);
  return o;
}

inline nlohmann::json cli_json(const Cluster& dir, const std::vector<std::string>& args) {
  const Output o = cli(dir, args);
  INFO("stderr: " << o.err);
  REQUIRE(o.code == 0);
  return nlohmann::json::parse(o.out);
}

// RFC 4180 records (quoted fields may hold commas, quotes and line breaks).
inline std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> record;
  std::string field;
  bool quoted = false, any = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') field += '"', ++i;
      else if (c == '"') quoted = false;
      else field += c;
    } else if (c == '"') {
      quoted = any = true;
    } else if (c == ',') {
      record.push_back(field), field.clear();
    } else if (c == '\n') {
      record.push_back(field), field.clear();
      records.push_back(record), record.clear();
      any = false;
    } else if (c != '\r') {
      field += c, any = true;
    }
  }
  if (any || !field.empty() || !record.empty()) record.push_back(field), records.push_back(record);
  return records;
}

}  // namespace sprout::cluster_test
