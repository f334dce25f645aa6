// The status without a coordinator (`sprout status --db`, `sprout dashboard --db`): its throughput is a rate over
// the time its recent results span, not a count over the last hour.
#include "sprout/status/status.hpp"

#include <catch2/catch.hpp>

#include "fixtures/store_fixture.hpp"

using namespace sprout;

namespace {
// A store with `n` results of one sweep of n + 5 jobs, received at start, start + step, ...
store::Store results_at(const std::string& path, int n, double start, double step) {
  store::Store s = store::Store::open(path);
  (void)s.add_sweep("s", "", 0, "{}", testing::make_jobs("c", n + 5), start - 10);
  for (int i = 0; i < n; ++i)
    REQUIRE(s.record_result(testing::make_result("c-s" + std::to_string(i), 4), start + i * step) ==
            store::RecordOutcome::recorded);
  return s;
}
}  // namespace

TEST_CASE("status --db: 12 results over 7 s are a rate over those 7 s, with the ETA of the 5 jobs left", "[status]") {
  testing::TempDir dir;
  store::Store s = results_at(dir.file("s.db"), 12, 1000.0, 7.0 / 11);
  const double now = 1007.0;
  const nlohmann::json body = status::status_body(status::sweeps_status(s), status::stored_snapshot(s, now), now);
  CHECK(body["throughput_per_h"].get<double>() == Approx(11 / 7.0 * 3600));
  CHECK(body["throughput_window_s"].get<double>() == Approx(7.0));
  CHECK(body["eta_s"].get<double>() == Approx(5 / (11 / 7.0)));
}

TEST_CASE("status --db: a sweep whose results are over an hour old, or a single result, has no rate", "[status]") {
  testing::TempDir dir;
  store::Store old = results_at(dir.file("old.db"), 12, 1000.0, 1.0);
  const double later = 1000.0 + 2 * 3600;
  nlohmann::json body = status::status_body(status::sweeps_status(old), status::stored_snapshot(old, later), later);
  CHECK(body["throughput_per_h"].get<double>() == 0.0);
  CHECK(body["eta_s"].get<double>() == -1.0);
  store::Store one = results_at(dir.file("one.db"), 1, 1000.0, 1.0);
  body = status::status_body(status::sweeps_status(one), status::stored_snapshot(one, 1001.0), 1001.0);
  CHECK(body["eta_s"].get<double>() == -1.0);
}
