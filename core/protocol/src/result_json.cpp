#include "sprout/protocol/result_json.hpp"

#include <climits>
#include <cmath>
#include <limits>

#include "sprout/protocol/json_read.hpp"
#include "sprout/protocol/job_json.hpp"

namespace sprout::protocol {
namespace {

using detail::json;
using detail::ObjectReader;
using detail::Where;

// Reals in results may be non-finite (a diverged episode's return); JSON has no such numbers.
json write_real(double x) {
  if (std::isnan(x)) return "NaN";
  if (std::isinf(x)) return x > 0 ? "Infinity" : "-Infinity";
  return x;
}

double read_any_real(const json& v, const Where& at) {
  if (v.is_string()) {
    const auto& s = v.get_ref<const std::string&>();
    if (s == "NaN") return std::numeric_limits<double>::quiet_NaN();
    if (s == "Infinity") return std::numeric_limits<double>::infinity();
    if (s == "-Infinity") return -std::numeric_limits<double>::infinity();
  } else if (v.is_number()) {
    return v.get<double>();
  }
  detail::fail(at, v, "not a real number", "a number, \"NaN\", \"Infinity\" or \"-Infinity\"");
}

json write_reals(const std::vector<double>& xs) {
  json a = json::array();
  for (double x : xs) a.push_back(write_real(x));
  return a;
}

std::vector<double> read_reals(const json& v, const Where& at) {
  const json& a = detail::read_array(v, at);
  std::vector<double> out;
  out.reserve(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(read_any_real(a[i], at / i));
  return out;
}

json write_actor(const ActorSnapshot& s) {
  return {{"parameters", write_reals(s.parameters)}, {"bn_running", write_reals(s.bn_running)},
          {"state_mask", write_reals(s.state_mask)}, {"action_mask", write_reals(s.action_mask)},
          {"episode", s.episode}};
}

ActorSnapshot read_actor(const json& v, const Where& at) {
  ObjectReader r(v, at, false);
  ActorSnapshot s;
  s.parameters = read_reals(r.require("parameters"), r.at("parameters"));
  s.bn_running = read_reals(r.require("bn_running"), r.at("bn_running"));
  s.state_mask = read_reals(r.require("state_mask"), r.at("state_mask"));
  s.action_mask = read_reals(r.require("action_mask"), r.at("action_mask"));
  s.episode = detail::read_int(r.require("episode"), r.at("episode"), -1, INT_MAX);
  r.finish("actor snapshot");
  return s;
}

// The columns of one curve object: every column an array as long as the first ("episode").
class Columns {
 public:
  Columns(const json& v, const Where& at) : reader_(v, at, false) {
    rows_ = detail::read_array(reader_.require("episode"), reader_.at("episode")).size();
  }
  std::size_t rows() const { return rows_; }
  const json& column(const std::string& key) {
    const json& a = detail::read_array(reader_.require(key), reader_.at(key));
    if (a.size() != rows_)
      detail::fail(reader_.at(key), a, "column length differs from /episode",
                   std::to_string(rows_) + " values (as many as \"episode\")");
    return a;
  }
  // A column that older writers leave out: null when absent.
  const json* optional_column(const std::string& key) {
    return reader_.find(key) ? &column(key) : nullptr;
  }
  Where at(const std::string& key, std::size_t i) const { return reader_.at(key) / i; }
  void finish(const std::string& what) const { reader_.finish(what); }

 private:
  ObjectReader reader_;
  std::size_t rows_ = 0;
};

json write_learning(const std::vector<LearningEpisode>& rows) {
  json episode = json::array(), steps = json::array(), ret = json::array(), disc = json::array(),
       stage = json::array();
  for (const auto& r : rows) {
    episode.push_back(r.episode);
    steps.push_back(r.steps);
    ret.push_back(write_real(r.return_));
    disc.push_back(write_real(r.discounted_return));
    stage.push_back(r.stage);
  }
  return {{"episode", episode}, {"steps", steps}, {"return", ret}, {"discounted_return", disc}, {"stage", stage}};
}

std::vector<LearningEpisode> read_learning(const json& v, const Where& at) {
  Columns c(v, at);
  const json &episode = c.column("episode"), &steps = c.column("steps"), &ret = c.column("return"),
             &disc = c.column("discounted_return"), &stage = c.column("stage");
  c.finish("learning curve");
  std::vector<LearningEpisode> out(c.rows());
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].episode = detail::read_int(episode[i], c.at("episode", i), 0, INT_MAX);
    out[i].steps = detail::read_int(steps[i], c.at("steps", i), 0, INT_MAX);
    out[i].return_ = read_any_real(ret[i], c.at("return", i));
    out[i].discounted_return = read_any_real(disc[i], c.at("discounted_return", i));
    out[i].stage = detail::read_int(stage[i], c.at("stage", i), 0, INT_MAX);
  }
  return out;
}

json write_tests(const std::vector<TestEpisode>& rows) {
  json episode = json::array(), index = json::array(), steps = json::array(), ret = json::array(),
       disc = json::array(), distance = json::array();
  for (const auto& r : rows) {
    episode.push_back(r.episode);
    index.push_back(r.index);
    steps.push_back(r.steps);
    ret.push_back(write_real(r.return_));
    disc.push_back(write_real(r.discounted_return));
    distance.push_back(write_real(r.distance));
  }
  return {{"episode", episode},          {"index", index}, {"steps", steps}, {"return", ret},
          {"discounted_return", disc}, {"distance", distance}};
}

std::vector<TestEpisode> read_tests(const json& v, const Where& at) {
  Columns c(v, at);
  const json &episode = c.column("episode"), &index = c.column("index"), &steps = c.column("steps"),
             &ret = c.column("return"), &disc = c.column("discounted_return");
  const json* distance = c.optional_column("distance");  // absent from results of builds before it: NaN
  c.finish("test curve");
  std::vector<TestEpisode> out(c.rows());
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].episode = detail::read_int(episode[i], c.at("episode", i), 0, INT_MAX);
    out[i].index = detail::read_int(index[i], c.at("index", i), 0, INT_MAX);
    out[i].steps = detail::read_int(steps[i], c.at("steps", i), 0, INT_MAX);
    out[i].return_ = read_any_real(ret[i], c.at("return", i));
    out[i].discounted_return = read_any_real(disc[i], c.at("discounted_return", i));
    out[i].distance = distance ? read_any_real((*distance)[i], c.at("distance", i))
                               : std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

const detail::NameTable<JobStatus>& status_names() {
  static const detail::NameTable<JobStatus> t{{"completed", JobStatus::completed}, {"diverged", JobStatus::diverged}};
  return t;
}

}  // namespace

json to_json(const JobResult& r) {
  json transfers = json::array();
  const std::vector<TransferShock> shocks = transfer_shocks(r);
  auto value = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
  for (const auto& s : shocks)
    transfers.push_back({{"episode", s.episode},
                         {"stage", s.stage},
                         {"shock",
                          {{"train_before", value(s.train_before)},
                           {"test_before", value(s.test_before)},
                           {"train_after", value(s.train_after)},
                           {"test_after", value(s.test_after)},
                           {"test_max_window", value(s.test_max_window)},
                           {"test_min_window", value(s.test_min_window)}}}});
  json divergence = nullptr;
  if (r.status == JobStatus::diverged)
    divergence = {{"episode", r.diverged_episode.value_or(-1)}, {"reason", r.diverged_reason}};
  json out = {{"job_id", r.job_id},
          {"build_id", r.build_id},
          {"status", detail::name_of(r.status, status_names())},
          {"divergence", divergence},
          {"learning", write_learning(r.learning)},
          {"tests", write_tests(r.tests)},
          {"transfers", transfers},
          {"final_actor", write_actor(r.final_actor)},
          {"best_actor", write_actor(r.best_actor)},
          {"wall_time_s", r.wall_time_s}};
  if (!r.resumed_from.empty()) out["resumed_from"] = r.resumed_from;  // absent for a run never interrupted
  if (r.spec) out["spec"] = to_json(*r.spec);
  return out;
}

JobResult parse_job_result(const json& j, const std::string& source_name) {
  const Where root{&source_name, ""};
  ObjectReader r(j, root, false);
  JobResult out;
  out.job_id = detail::read_string(r.require("job_id"), r.at("job_id"));
  out.build_id = detail::read_string(r.require("build_id"), r.at("build_id"));
  out.status = detail::read_name(r.require("status"), r.at("status"), status_names());
  const json& divergence = r.require("divergence");
  if (out.status == JobStatus::diverged) {
    ObjectReader d(divergence, r.at("divergence"), false);
    out.diverged_episode = detail::read_int(d.require("episode"), d.at("episode"), -1, INT_MAX);
    out.diverged_reason = detail::read_string(d.require("reason"), d.at("reason"));
    d.finish("divergence");
  } else if (!divergence.is_null()) {
    detail::fail(r.at("divergence"), divergence, "a completed job has no divergence", "null");
  }
  out.learning = read_learning(r.require("learning"), r.at("learning"));
  out.tests = read_tests(r.require("tests"), r.at("tests"));
  const json& transfers = detail::read_array(r.require("transfers"), r.at("transfers"));
  for (std::size_t i = 0; i < transfers.size(); ++i) {
    ObjectReader t(transfers[i], r.at("transfers") / i, false);
    Transfer tr;
    tr.episode = detail::read_int(t.require("episode"), t.at("episode"), 0, INT_MAX);
    tr.stage = detail::read_int(t.require("stage"), t.at("stage"), 1, INT_MAX);
    t.find("shock");  // derived from the curves (transfer_shocks), so not read back
    t.finish("transfer");
    out.transfers.push_back(tr);
  }
  out.final_actor = read_actor(r.require("final_actor"), r.at("final_actor"));
  out.best_actor = read_actor(r.require("best_actor"), r.at("best_actor"));
  out.wall_time_s = detail::read_real(r.require("wall_time_s"), r.at("wall_time_s"),
                                      {0.0, std::numeric_limits<double>::infinity()});
  if (const json* resumed = r.find("resumed_from")) {
    const json& episodes = detail::read_array(*resumed, r.at("resumed_from"));
    for (std::size_t i = 0; i < episodes.size(); ++i)
      out.resumed_from.push_back(detail::read_int(episodes[i], r.at("resumed_from") / i, 0, INT_MAX));
  }
  if (const json* spec = r.find("spec"); spec != nullptr && !spec->is_null())
    out.spec = parse_job_spec(*spec, source_name + " at /spec");
  r.finish("the job result");
  return out;
}

}  // namespace sprout::protocol
