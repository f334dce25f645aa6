// GET /api/job/gait.svg: a stored job's gait strip, drawn as `sprout env render --db DB --job ID` draws it
// (report/gait.hpp): sprout-worker runs as a subprocess on the stored result, so the dashboard links no physics.
#include <atomic>
#include <chrono>
#include <deque>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "sprout/dashboard/api.hpp"
#include "sprout/report/gait.hpp"
#include "sprout/util/files.hpp"

namespace sprout::dashboard {
namespace {
constexpr std::size_t kCached = 64;              // strips kept (a few hundred kB each at most)
constexpr std::chrono::seconds kRenderTimeout{60};  // a Humanoid's 1,000 steps take a few seconds
constexpr int kMaxWaiting = 4;  // requests queued behind a render: more get 503 and keep the server's threads free

// The last line of the worker's output: its error, for the answer.
std::string last_line(const std::string& text) {
  std::string t = text;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  const auto at = t.rfind('\n');
  return at == std::string::npos ? t : t.substr(at + 1);
}
}  // namespace

struct Api::Gaits {
  std::mutex render;  // at most one render at a time: each is a core for a second or more
  std::atomic<int> waiting{0};
  std::mutex cache_mutex;
  std::deque<std::pair<std::string, std::shared_ptr<const std::string>>> cache;  // (job id + policy, SVG), oldest first

  std::shared_ptr<const std::string> find(const std::string& key) {
    std::lock_guard lock(cache_mutex);
    for (const auto& [k, svg] : cache)
      if (k == key) return svg;
    return nullptr;
  }
  void keep(const std::string& key, std::shared_ptr<const std::string> svg) {
    std::lock_guard lock(cache_mutex);
    cache.emplace_back(key, std::move(svg));
    if (cache.size() > kCached) cache.pop_front();
  }
};

std::shared_ptr<Api::Gaits> Api::make_gaits() { return std::make_shared<Gaits>(); }

std::string Api::gait_svg(const Params& params) {
  const auto param = [&](const char* name, const char* fallback) {
    const auto it = params.find(name);
    return it == params.end() || it->second.empty() ? std::string(fallback) : it->second;
  };
  const std::string given = param("id", "");
  if (given.empty()) throw ApiError(400, "missing parameter id");
  const report::GaitFlags flags{"parameter id", "parameter policy"};
  const std::string policy = [&] {
    try {
      return report::gait_policy(param("policy", "best"), flags.policy);
    } catch (const report::GaitError& e) {
      throw ApiError(400, e.what());
    }
  }();
  std::unique_ptr<report::StoredGait> gait;
  {
    auto store = store::Store::open_read_only(db_path_);  // its own: a render is rare and takes far longer
    try {
      gait = std::make_unique<report::StoredGait>(store, given, policy, flags);
    } catch (const report::GaitError& e) {
      throw ApiError(e.problem() == report::GaitProblem::bad_parameter ? 400 : 404, e.what());
    }
  }
  const std::string key = gait->job_id() + " " + policy;
  if (const auto svg = gaits_->find(key)) return *svg;
  if (gaits_->waiting.fetch_add(1) >= kMaxWaiting) {
    gaits_->waiting.fetch_sub(1);
    throw ApiError(503, "parameter id: other gait strips are being drawn: try again in a few seconds");
  }
  struct Leave {
    std::atomic<int>& n;
    ~Leave() { n.fetch_sub(1); }
  } leave{gaits_->waiting};
  std::lock_guard lock(gaits_->render);
  if (const auto svg = gaits_->find(key)) return *svg;  // drawn while this one waited
  const std::string out = gait->dir() + "/gait.svg";
  const report::WorkerRun run =
      report::run_worker(report::worker_executable(), gait->render_args({"--out", out}), gait->dir(), kRenderTimeout);
  if (run.timed_out) throw ApiError(500, "sprout-worker env render took longer than 60 s: stopped");
  if (run.exit_code != 0) {
    spdlog::warn("dashboard: env render of job {} failed: {}", gait->job_id(), run.output);
    throw ApiError(500, "sprout-worker env render failed (exit " + std::to_string(run.exit_code) + "): " +
                            last_line(run.output));
  }
  std::error_code ec;
  const bool wrote = std::filesystem::exists(out, ec);
  auto svg = std::make_shared<const std::string>(wrote ? util::read_text_file(out, "the gait strip") : "");
  if (svg->empty()) throw ApiError(500, "sprout-worker env render wrote no SVG");
  gaits_->keep(key, svg);
  return *svg;
}

}  // namespace sprout::dashboard
