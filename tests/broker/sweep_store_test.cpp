// A sweep streamed into the store (ingest::store_sweep): the same jobs, labels and counts as expand() and the
// whole-vector add_sweep, the file's text kept, and nothing stored when a late block is invalid; and the
// coordinator's SweepStream, checked first and then handed over in chunks.
#include <catch2/catch.hpp>

#include <chrono>
#include <thread>

#include <nlohmann/json.hpp>

#include "sprout/broker/broker.hpp"
#include "sprout/ingest/sweep_store.hpp"
#include "sprout/sweep/sweep.hpp"
#include "sprout/util/error.hpp"
#include "fixtures/store_fixture.hpp"

using namespace sprout;

namespace {
// Two blocks that share their seed-0..2 jobs (the second repeats them under its own label), more jobs than one
// store chunk, and 2 configurations per block.
const char* kSweep = R"(// comments are kept in sweeps.source
{"name": "streamed", "priority": 2,
 "base": {"env": {"name": "dummy"}, "algorithm": {"name": "dummy"},
          "budget": {"learning_episodes": 1, "test_episodes": 1}},
 "grid": [
   {"name": "a", "seeds": {"from": 0, "to": 4999}, "axes": {"budget.learning_episodes": [1, 2]}},
   {"name": "b", "seeds": {"from": 0, "to": 2}, "axes": {"budget.learning_episodes": [2, 3]}}
 ]})";

sweep::SweepFile parse(const std::string& text) {
  return sweep::parse_sweep(nlohmann::json::parse(text, nullptr, true, /*ignore_comments=*/true), "streamed.json");
}
}  // namespace

TEST_CASE("a sweep streamed into the store holds what the whole expansion would", "[sweep][store]") {
  const auto file = parse(kSweep);
  const auto whole = sweep::expand(file);
  testing::TempDir dir;
  auto streamed = store::Store::open(dir.file("streamed.db"));
  auto at_once = store::Store::open(dir.file("at_once.db"));
  const auto s = ingest::store_sweep(streamed, file, kSweep, 100.0);
  const auto w = at_once.add_sweep(file.name, file.description, file.priority, kSweep, ingest::to_new_jobs(whole), 100.0);

  REQUIRE(whole.jobs.size() == 10003);  // more than two chunks
  CHECK(s.jobs == whole.jobs.size());
  CHECK(s.counts.jobs.empty());
  CHECK(s.counts.configurations == whole.configurations);
  REQUIRE(s.counts.blocks.size() == 2);
  CHECK(s.counts.blocks[1].jobs == whole.blocks[1].jobs);
  CHECK(s.counts.blocks[1].new_jobs == whole.blocks[1].new_jobs);
  CHECK(s.report.new_jobs == w.new_jobs);
  CHECK(s.report.new_memberships == w.new_memberships);
  const std::string rows = "SELECT group_concat(j.id || ' ' || j.configuration || ' ' || m.block || ' ' || m.label || ' ' "
                           "|| j.priority, ',') FROM (SELECT * FROM jobs ORDER BY key) j JOIN sweep_jobs m ON m.job = j.key";
  const auto text_of = [&](store::Store& st) {
    store::Query q = st.database().query(rows);
    return q->step() ? q->column_text(0) : std::string();
  };
  CHECK(text_of(streamed) == text_of(at_once));
  CHECK(testing::count(streamed, "SELECT COUNT(*) FROM sweeps WHERE source LIKE '// comments are kept%'") == 1);

  // Again: idempotent.
  const auto again = ingest::store_sweep(streamed, file, kSweep, 200.0);
  CHECK(again.report.new_jobs == 0);
  CHECK(testing::count(streamed, "SELECT COUNT(*) FROM jobs") == 10003);
}

TEST_CASE("a sweep whose last block is invalid stores nothing, though earlier chunks were written", "[sweep][store]") {
  std::string text = kSweep;
  text.replace(text.find("[2, 3]"), 6, "[2, -3]");  // block b's second value is no episode count
  const auto file = parse(text);
  testing::TempDir dir;
  auto store = store::Store::open(dir.file("s.db"));
  CHECK_THROWS_AS(ingest::store_sweep(store, file, text, 100.0), util::InputError);
  CHECK(testing::count(store, "SELECT COUNT(*) FROM jobs") == 0);
  CHECK(testing::count(store, "SELECT COUNT(*) FROM sweeps") == 0);
  CHECK(testing::count(store, "SELECT COUNT(*) FROM sweep_jobs") == 0);
}

namespace {
// Waits for the stream to leave `checking` (the check runs on the stream's thread).
ingest::SweepStream::State settled(ingest::SweepStream& stream) {
  for (int i = 0; i < 2000 && stream.state() == ingest::SweepStream::State::checking; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return stream.state();
}
}  // namespace

TEST_CASE("a sweep stream hands over every job in chunks, a few ahead, and nothing for an invalid sweep",
          "[sweep][store]") {
  const auto file = parse(kSweep);
  const auto whole = ingest::to_new_jobs(sweep::expand(file));
  ingest::SweepStream stream([file] { return file; }, 1000);
  REQUIRE(settled(stream) == ingest::SweepStream::State::streaming);
  CHECK(stream.jobs() == whole.size());
  std::vector<store::NewJob> got;
  for (int i = 0; i < 4000 && stream.state() != ingest::SweepStream::State::finished; ++i) {
    if (auto chunk = stream.next_chunk()) {
      CHECK(chunk->size() <= 1000);
      got.insert(got.end(), chunk->begin(), chunk->end());
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  REQUIRE(got.size() == whole.size());
  for (std::size_t i = 0; i < got.size(); ++i) CHECK((got[i].id == whole[i].id && got[i].label == whole[i].label));

  std::string text = kSweep;
  text.replace(text.find("[2, 3]"), 6, "[2, -3]");
  ingest::SweepStream bad([&] { return parse(text); }, 1000);
  CHECK(settled(bad) == ingest::SweepStream::State::invalid);
  CHECK_THAT(bad.error(), Catch::Contains("streamed.json"));
  CHECK_FALSE(bad.next_chunk());

  // Destroyed with chunks waiting and more to come: its thread ends, nothing hangs.
  { ingest::SweepStream abandoned([file] { return file; }, 10); }
}
