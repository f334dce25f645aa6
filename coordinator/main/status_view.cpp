#include "status_view.hpp"

#include <cstdio>
#include <string>

namespace sprout::cli {
namespace {
// "42 s", "17 min", "3.2 h".
std::string duration_text(double s) {
  char text[32];
  if (s < 120) std::snprintf(text, sizeof text, "%.0f s", s);
  else if (s < 7200) std::snprintf(text, sizeof text, "%.0f min", s / 60);
  else std::snprintf(text, sizeof text, "%.1f h", s / 3600);
  return text;
}

// A string entry of a worker's free-form info, or `fallback` (info comes from the worker: any JSON at all).
std::string info_text(const nlohmann::json& info, const char* key, const std::string& fallback) {
  if (!info.is_object()) return fallback;
  const auto it = info.find(key);
  return it != info.end() && it->is_string() ? it->get<std::string>() : fallback;
}
}  // namespace

void print_status(const nlohmann::json& status) {
  std::printf("%-28s %7s %8s %8s %7s %7s %9s %10s\n", "sweep", "total", "pending", "running", "done", "failed",
              "diverged", "cancelled");
  for (const auto& s : status["sweeps"])
    std::printf("%-28s %7lld %8lld %8lld %7lld %7lld %9lld %10lld\n", s["name"].get<std::string>().c_str(),
                s["total"].get<long long>(), s["pending"].get<long long>(), s["running"].get<long long>(),
                s["done"].get<long long>(), s["failed"].get<long long>(), s["diverged"].get<long long>(),
                s["cancelled"].get<long long>());
  for (const auto& s : status["sweeps"]) {
    if (!s.contains("rungs")) continue;
    std::printf("%s: search, jobs finished per rung:", s["name"].get<std::string>().c_str());
    for (const auto& r : s["rungs"])
      std::printf("  rung %lld %lld/%lld", r["rung"].get<long long>(), r["finished"].get<long long>(),
                  r["jobs"].get<long long>());
    std::printf("  (sprout query search: each configuration)\n");
  }
  if (status.contains("workers") && !status["workers"].empty()) {
    std::printf("\n%-36s %6s %5s %-20s %s\n", "worker", "slots", "jobs", "slurm job", "last seen");
    for (const auto& w : status["workers"]) {
      const auto& info = w["info"];
      std::string slurm = info_text(info, "SLURM_JOB_ID", "-");
      const std::string task = info_text(info, "SLURM_ARRAY_TASK_ID", "");
      if (!task.empty()) slurm = info_text(info, "SLURM_ARRAY_JOB_ID", slurm) + "_" + task;
      std::printf("%-36s %6d %5d %-20s %.1fs ago\n", w["worker_id"].get<std::string>().c_str(), w["slots"].get<int>(),
                  w["jobs"].get<int>(), slurm.c_str(), w["last_seen_s"].get<double>());
    }
  }
  if (status.contains("throughput_per_h")) {
    const double eta = status.value("eta_s", -1.0);
    std::printf("\nthroughput %.1f jobs/h over the last %s, ETA %s\n", status.value("throughput_per_h", 0.0),
                duration_text(status.value("throughput_window_s", 0.0)).c_str(),
                eta < 0 ? "unknown" : duration_text(eta).c_str());
  }
}

}  // namespace sprout::cli
