// Job spec versions across a sweep's life: a sweep stored before version 2 keeps version 1's defaults when its
// file is stored again (a default changed by an upgrade never adds other jobs to it), a new sweep takes the
// newest, equivalent specs share one id whatever version they were read in, and a file that names another
// version than its stored sweep's is refused with nothing stored.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "broker/broker_fixture.hpp"
#include "sprout/ingest/sweep_store.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/store/schema.hpp"
#include "sprout/sweep/sweep.hpp"
#include "sprout/util/error.hpp"
#include "fixtures/store_fixture.hpp"

using namespace sprout;
using namespace std::chrono_literals;

namespace {
// A DDPG block (whose inverting_grad is left to the version's default) and an NFAC block (no default changed).
nlohmann::json two_blocks(const std::string& name) {
  return {{"name", name},
          {"base", {{"env", {{"name", "point_mass"}}}, {"budget", {{"learning_episodes", 3}}}}},
          {"seeds", 2},
          {"grid", nlohmann::json::array({{{"name", "ddpg"}, {"set", {{"algorithm.name", "ddpg"}}}},
                                          {{"name", "nfac"}, {"set", {{"algorithm.name", "nfac"}}}}})}};
}

sweep::SweepFile parse(const nlohmann::json& doc) { return sweep::parse_sweep(doc, "hc.json"); }

// The stored specs of a sweep's block, in creation order.
std::vector<std::string> specs_of(store::Store& s, const std::string& sweep, const std::string& block) {
  store::Query q = s.database().query(
      "SELECT j.spec FROM jobs j JOIN sweep_jobs m ON m.job = j.key JOIN sweeps w ON w.id = m.sweep "
      "WHERE w.name = ?1 AND m.block = ?2 ORDER BY j.key");
  q->bind(1, sweep);
  q->bind(2, block);
  std::vector<std::string> out;
  while (q->step()) out.push_back(q->column_text(0));
  return out;
}

std::vector<std::string> ids_of(const sweep::SweepFile& file, const std::string& block) {
  std::vector<std::string> out;
  for (const auto& j : sweep::expand(file).jobs)
    if (j.labels.front().block == block) out.push_back(j.id);
  return out;
}
}  // namespace

TEST_CASE("job spec version 2 makes inverting_grad true, and equivalent specs keep one id", "[protocol]") {
  const auto v1 = protocol::parse_job_spec({{"spec_version", 1}}, "v1");
  const auto v2 = protocol::parse_job_spec(nlohmann::json::object(), "v2");  // absent: the newest
  CHECK_FALSE(v1.algorithm.ddpg.inverting_grad);
  CHECK(v2.algorithm.ddpg.inverting_grad);
  CHECK(protocol::job_id(v1) != protocol::job_id(v2));
  // Written out, every field is explicit: version 1 reads the canonical text of a version-2 spec as meant.
  CHECK(protocol::parse_job_spec(protocol::to_json(v2), "canonical") == v2);
  const auto explicit_v1 = protocol::parse_job_spec(
      {{"spec_version", 1}, {"algorithm", {{"params", {{"inverting_grad", true}}}}}}, "explicit");
  CHECK(protocol::job_id(explicit_v1) == protocol::job_id(v2));
  const nlohmann::json nfac = {{"algorithm", {{"name", "nfac"}}}};
  nlohmann::json nfac_v1 = nfac;
  nfac_v1["spec_version"] = 1;
  CHECK(protocol::job_id(protocol::parse_job_spec(nfac, "a")) == protocol::job_id(protocol::parse_job_spec(nfac_v1, "b")));
  CHECK_FALSE(protocol::default_job_spec(1).algorithm.ddpg.inverting_grad);
  CHECK(protocol::default_job_spec(protocol::kJobSpecVersion) == protocol::JobSpec{});
}

TEST_CASE("a sweep stored before job spec version 2 keeps version 1's defaults when stored again", "[sweep][store]") {
  testing::TempDir dir;
  const std::string path = dir.file("old.db");
  {  // A database of schema 6, as the coordinator before spec version 2 left it.
    store::Database db(path, 0x6, 1000);
    store::migrate(db, 6);
    db.exec("INSERT INTO sweeps (name, created, source) VALUES ('hc', 0, '{}');");
  }
  auto s = store::Store::open(path);
  REQUIRE(s.sweep_spec_version("hc") == 1);
  const auto file = parse(two_blocks("hc"));
  const auto first = ingest::store_sweep(s, file, "{}", 1.0);
  CHECK(first.report.new_jobs == 4);
  for (const auto& spec : specs_of(s, "hc", "ddpg")) CHECK_THAT(spec, Catch::Contains(R"("inverting_grad":false)"));
  auto v1 = two_blocks("hc");
  v1["base"]["spec_version"] = 1;
  std::vector<std::string> stored_ids;
  for (const auto& spec : specs_of(s, "hc", "ddpg"))
    stored_ids.push_back(protocol::job_id(protocol::parse_job_spec(nlohmann::json::parse(spec), "stored")));
  CHECK(stored_ids == ids_of(parse(v1), "ddpg"));
  CHECK(ingest::store_sweep(s, file, "{}", 2.0).report.new_jobs == 0);

  SECTION("a new sweep of the same blocks takes the newest version: other DDPG jobs, the same NFAC jobs") {
    const auto fresh = ingest::store_sweep(s, parse(two_blocks("hc-new")), "{}", 3.0);
    CHECK(s.sweep_spec_version("hc-new") == protocol::kJobSpecVersion);
    CHECK(fresh.report.new_jobs == 2);
    for (const auto& spec : specs_of(s, "hc-new", "ddpg")) CHECK_THAT(spec, Catch::Contains(R"("inverting_grad":true)"));
    CHECK(specs_of(s, "hc-new", "nfac") == specs_of(s, "hc", "nfac"));
  }
  SECTION("a file naming another version than the stored sweep's is refused, and nothing is stored") {
    auto v2 = two_blocks("hc");
    v2["base"]["spec_version"] = 2;
    try {
      (void)ingest::store_sweep(s, parse(v2), "{}", 4.0);
      FAIL("no error");
    } catch (const util::InputError& e) {
      CHECK(e.context().file == "hc.json");
      CHECK(e.context().path == "/base/spec_version");
      CHECK(e.context().expected == "1 (or leave the key out)");
    }
    CHECK(s.progress("hc")->total() == 4);
    CHECK(s.sweep_spec_version("hc") == 1);
  }
}

TEST_CASE("a sweep file names its job spec version in base, once for the whole sweep", "[sweep]") {
  auto doc = two_blocks("x");
  doc["base"]["spec_version"] = 3;
  CHECK_THROWS_WITH(parse(doc), Catch::Contains("/base/spec_version") && Catch::Contains("[1, 2]"));
  doc["base"]["spec_version"] = 1;
  CHECK(parse(doc).spec_version == 1);
  doc["grid"][0]["set"]["spec_version"] = 2;
  CHECK_THROWS_WITH(parse(doc), Catch::Contains("/grid/0/set/spec_version") && Catch::Contains("base.spec_version"));
  doc["grid"][0]["set"].erase("spec_version");
  doc["grid"][1]["axes"] = {{"spec_version", {1, 2}}};
  CHECK_THROWS_WITH(parse(doc), Catch::Contains("/grid/1/axes/spec_version"));
}

TEST_CASE("SUBMIT keeps a stored sweep's job spec version, and refuses a file naming another", "[broker]") {
  broker_test::Rig rig(1);  // its sweep "b" was stored in the newest version
  auto client = rig.peer();
  nlohmann::json b = two_blocks("b");
  b["base"]["spec_version"] = 1;
  client->send(protocol::make_message(protocol::msg::kSubmit, {{"request_id", "s1"}, {"sweep", b}, {"source", "b.json"}}));
  const auto error = rig.await(*client, protocol::msg::kError);
  REQUIRE(error);
  CHECK(error->string_field("request_id") == "s1");
  CHECK_THAT(error->string_field("message"), Catch::Contains("b.json") && Catch::Contains("/base/spec_version"));
  CHECK(rig.store().progress("b")->total() == 1);

  b["base"].erase("spec_version");
  client->send(protocol::make_message(protocol::msg::kSubmit, {{"request_id", "s2"}, {"sweep", b}}));
  const auto submitted = rig.await(*client, protocol::msg::kSubmitted, 30s);
  REQUIRE(submitted);
  CHECK(submitted->int_field("new_jobs") == 4);
  CHECK(rig.store().sweep_spec_version("b") == protocol::kJobSpecVersion);
  for (const auto& spec : specs_of(rig.store(), "b", "ddpg")) CHECK_THAT(spec, Catch::Contains(R"("inverting_grad":true)"));
}
