// A running job's live curve: the broker keeps, per lease, a bounded sample of its heartbeats' progress and
// publishes it on the LiveBoard, where /api/job finds it before the job's result arrives.
#include <catch2/catch.hpp>

#include <climits>

#include "broker_fixture.hpp"
#include "sprout/dashboard/api.hpp"
#include "sprout/status/status.hpp"

using namespace sprout;
using namespace sprout::broker_test;

namespace {
nlohmann::json progress_beat(const std::string& worker_id, const std::string& job_id, const std::string& lease_id,
                             std::int64_t episode, double train) {
  const nlohmann::json entry = {{"job_id", job_id}, {"lease_id", lease_id}, {"episode", episode}, {"total", 600},
                                {"stage", episode > 1000 ? 1 : 0}, {"train_return", train}, {"test_return", nullptr}};
  return protocol::make_message(msg::kHeartbeat, {{"worker_id", worker_id}, {"jobs", nlohmann::json::array({entry})}});
}
}  // namespace

TEST_CASE("a live curve keeps at most 257 points sampled uniformly whatever the heartbeats", "[status]") {
  status::LiveCurve curve;
  for (std::int32_t e = 1; e <= 100000; ++e) {
    curve.add({e * 20000, static_cast<float>(e), NAN, 0});
    REQUIRE(curve.points().size() <= status::LiveCurve::kMaxPoints + 1);
    REQUIRE(curve.points().capacity() <= status::LiveCurve::kMaxPoints + 1);
  }
  const auto& p = curve.points();
  CHECK(p.size() > status::LiveCurve::kMaxPoints / 2);
  CHECK(p.front().episode == 20000);
  CHECK(p.back().episode == 100000 * 20000);  // the newest is always there
  const std::int32_t step = p[1].episode - p[0].episode;
  for (std::size_t i = 1; i + 1 < p.size(); ++i) CHECK(p[i].episode - p[i - 1].episode == step);  // uniform
  // A repeated or older episode changes nothing.
  const auto before = p.size();
  curve.add({5, 1.0f, 1.0f, 0});
  curve.add({p.back().episode, 1.0f, 1.0f, 0});
  CHECK(curve.points().size() == before);
}

TEST_CASE("a running job's heartbeats give a bounded live curve in api job that goes with the lease",
          "[broker][dashboard]") {
  auto board = std::make_shared<status::LiveBoard>();
  broker::BrokerOptions options;
  options.board = board;
  Rig rig(1, options);
  auto w = rig.peer();
  w->send(ready("w1"));
  const auto lease = rig.await(*w, msg::kLease);
  REQUIRE(lease);
  const std::string job = lease->string_field("job_id"), lease_id = lease->string_field("lease_id");
  dashboard::Api api(rig.path(), board);

  // A few heartbeats: the page has a curve with those points before the job finishes.
  for (int e = 1; e <= 3; ++e) {
    w->send(progress_beat("w1", job, lease_id, e * 10, 100.0 * e));
    REQUIRE(rig.await(*w, msg::kHeartbeat));
  }
  rig.pump(*w, 1200ms);  // the board is published once a second
  nlohmann::json page = api.job({{"id", job}});
  CHECK(page["state"] == "leased");
  CHECK(page["curve"]["train"].empty());
  REQUIRE(page["live"].is_object());
  CHECK(page["live"]["episode"] == nlohmann::json::array({10, 20, 30}));
  CHECK(page["live"]["train"] == nlohmann::json::array({100.0, 200.0, 300.0}));
  CHECK(page["live"]["test"] == nlohmann::json::array({nullptr, nullptr, nullptr}));

  // A flood of heartbeats with large episode numbers: the curve stays bounded.
  const std::int64_t large = 1000000;
  for (int i = 1; i <= 3000; ++i) {
    w->send(progress_beat("w1", job, lease_id, large + 100000LL * i, i));
    if (i % 200 == 0) rig.pump(*w, 20ms);
  }
  rig.pump(*w, 1500ms);
  const auto snapshot = board->read();
  REQUIRE(snapshot->curves.count(job) == 1);
  const auto& points = snapshot->curves.at(job)->points();
  CHECK(points.size() <= status::LiveCurve::kMaxPoints + 1);
  CHECK(points.size() > status::LiveCurve::kMaxPoints / 2);
  CHECK(points.front().episode == 10);
  CHECK(points.back().episode == large + 100000LL * 3000);
  CHECK(points.back().stage == 1);
  page = api.job({{"id", job}});
  CHECK(page["live"]["episode"].size() == points.size());
  // An episode beyond 32 bits is clamped, and then nothing is past it: the worker only stops its own job's curve.
  w->send(progress_beat("w1", job, lease_id, 1LL << 50, 1));
  w->send(progress_beat("w1", job, lease_id, (1LL << 50) + 1, 1));
  rig.pump(*w, 1200ms);
  CHECK(board->read()->curves.at(job)->points().back().episode == INT32_MAX);
  CHECK(board->read()->curves.at(job)->points().size() <= status::LiveCurve::kMaxPoints + 1);

  // Its result ends the lease: the stored curve replaces the live one.
  w->send(result("w1", job, result_of(rig.spec(0)), lease_id));
  REQUIRE(rig.await(*w, msg::kAck));
  rig.pump(*w, 1200ms);
  CHECK(board->read()->curves.count(job) == 0);
  page = api.job({{"id", job}});
  CHECK(page["live"].is_null());
  CHECK_FALSE(page["curve"]["train"].empty());
}
