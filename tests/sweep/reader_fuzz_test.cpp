// A bounded fuzz run of the JSON input readers (issue 11): sweep files (sweep::load_sweep_file, sweep::expand)
// and job specs (protocol::load_job_spec), in process on thousands of inputs, then through `sprout sweep expand`
// and `sprout-worker run` on a sample. Every input starts from a real one (files of sweeps/ and the jobs they
// expand to) and is mutated as text (bytes flipped, cut, deleted, duplicated or swapped; tokens such as 1e999,
// NaN, NUL or bytes that are not UTF-8 put in) or as a JSON tree (a node replaced by another type, an odd number,
// a long string or 100000 levels of nesting, deleted, or given a duplicate or an unknown key).
//
// A reader must accept an input whole or throw util::InputError whose message starts with the file and stays one
// short line; what it accepts must expand, read back from its canonical text with the same job id and keep that
// id when re-serialised. The CLIs must exit 0 exactly when the reader accepts, 2 otherwise, never by a signal.
//
// SPROUT_FUZZ_SEED overrides the seed (fixed by default, so that CI tries the same inputs); SPROUT_FUZZ_SECONDS
// the in-process time of the two readers together (default 12 s). A defect is reported with its seed and input.
#include <catch2/catch.hpp>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <typeinfo>

#include "fixtures/cli_fixture.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/json_text.hpp"
#include "sprout/sweep/sweep.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"

using namespace sprout;
using namespace sprout::cluster_test;
using json = nlohmann::json;

namespace {

constexpr std::uint64_t kDefaultSeed = 20261111;
constexpr std::size_t kMaxMessage = 2048;   // an error is one readable line, however large the input
constexpr std::size_t kMaxExpanded = 5000;  // combinations expanded in process (more only costs time)
constexpr int kProcessInputs = 40;          // inputs run through each CLI
constexpr std::size_t kMinInputs = 200;     // in process, whatever the time budget
constexpr std::size_t kMaxReports = 10;     // defects reported in full
constexpr std::size_t kMaxInput = 2 << 20;  // bytes of a mutated input

std::uint64_t fuzz_seed() {
  const char* s = std::getenv("SPROUT_FUZZ_SEED");
  return s && *s ? std::strtoull(s, nullptr, 10) : kDefaultSeed;
}

// The in-process time of one reader: half of SPROUT_FUZZ_SECONDS.
std::chrono::duration<double> reader_budget() {
  const char* s = std::getenv("SPROUT_FUZZ_SECONDS");
  return std::chrono::duration<double>((s && *s ? std::strtod(s, nullptr) : 12.0) / 2);
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The input as a report can show it: bytes outside printable ASCII escaped, cut after `limit`.
std::string printable(const std::string& text, std::size_t limit = 400) {
  std::string out;
  for (const unsigned char c : text.substr(0, limit)) {
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    }
  }
  return text.size() > limit ? out + "... (" + std::to_string(text.size()) + " bytes)" : out;
}

// ---- The real inputs everything starts from.

const char* const kSweepFiles[] = {"sweeps/smoke.json", "sweeps/dummy-50.json", "sweeps/shock/hc-nfac.json",
                                   "sweeps/repro/hc-plan-search.json", "sweeps/repro2/search-nodl-hc.json"};

// What those files leave out: exclusions, seed ranges and lists, ties, split, start_empty, explicit plans.
const char* const kFeatureSweep = R"(// every part of the format, on small point_mass jobs
{
  "name": "fuzz-features",
  "description": "point_mass, the dummy agent",
  "priority": -3,
  "base": {"env": {"name": "point_mass", "params": {"max_steps": 5}}, "algorithm": {"name": "dummy"},
           "budget": {"learning_episodes": 3, "test_episodes": 1}},
  "seeds": {"from": 4, "to": 5},
  "exclude": [{"transfer.method": "none", "seed": 5}],
  "grid": [
    {"name": "axes", "set": {"env.params.target": 0.25},
     "axes": {"env.params.step_size": [0.1, 0.2], "transfer.method": ["none", "ewc"]},
     "plans": {"explicit": [[["dim0"], ["dim1", "dim2", "dim3"]]]}, "seeds": [7, 9]},
    {"name": "tied", "set": {"transfer.method": "initialization"},
     "plans": {"generate": {"groups": ["dim0", "dim1", "second_half"], "ties": [["dim0", "dim1"]],
                            "start_empty": true}},
     "exclude": [{"development.informed": false}]},
    {"name": "split", "set": {"transfer.method": "ewc", "transfer.ewc.beta": 0.5},
     "plans": {"generate": {"groups": ["first_half"], "split": true}}, "seeds": 1},
    {}
  ]
}
)";

// A job of a few milliseconds for `sprout-worker run`: the dummy env and agent.
const char* const kQuickJob = R"({"env": {"name": "dummy"}, "algorithm": {"name": "dummy"},
  "budget": {"learning_episodes": 3, "test_episodes": 1}, "seed": 7})";

struct Original {
  std::string name;
  std::string text;
};

std::vector<Original> sweep_originals() {
  std::vector<Original> out;
  for (const char* file : kSweepFiles) out.push_back({file, slurp(std::string(SPROUT_SOURCE_DIR) + "/" + file)});
  out.push_back({"the feature sweep", kFeatureSweep});
  return out;
}

// Job specs: the sparse quick job, and the first, middle and last jobs of each original sweep (canonical text, and
// indented like a hand-written file).
std::vector<Original> spec_originals() {
  std::vector<Original> out = {{"the quick job", kQuickJob}};
  for (const auto& o : sweep_originals()) {
    const auto expansion = sweep::expand(sweep::parse_sweep(json::parse(o.text, nullptr, true, true), o.name));
    const auto& jobs = expansion.jobs;
    for (const std::size_t i : {std::size_t{0}, jobs.size() / 2, jobs.size() - 1}) {
      out.push_back({o.name + " job " + std::to_string(i), jobs[i].canonical_text});
      out.push_back({o.name + " job " + std::to_string(i) + ", indented", json::parse(jobs[i].canonical_text).dump(2)});
    }
  }
  return out;
}

// ---- Mutations.

std::string escape_token(const std::string& key) {
  std::string out;
  for (const char c : key) out += c == '~' ? "~0" : c == '/' ? "~1" : std::string(1, c);
  return out;
}

// Where the JSON value starts: after the blank space and comments a sweep file may start with.
std::size_t comments_end(const std::string& text) {
  std::size_t at = 0;
  while (at < text.size()) {
    if (std::isspace(static_cast<unsigned char>(text[at]))) {
      ++at;
    } else if (text.compare(at, 2, "//") == 0) {
      at = std::min(text.size(), text.find('\n', at));
    } else if (text.compare(at, 2, "/*") == 0) {
      const std::size_t end = text.find("*/", at + 2);
      at = end == std::string::npos ? text.size() : end + 2;
    } else {
      break;
    }
  }
  return at;
}

// The JSON pointer of every node of `v`, `at` first.
void collect_nodes(const json& v, const std::string& at, std::vector<std::string>& out) {
  out.push_back(at);
  if (v.is_object())
    for (const auto& [key, child] : v.items()) collect_nodes(child, at + "/" + escape_token(key), out);
  else if (v.is_array())
    for (std::size_t i = 0; i < v.size(); ++i) collect_nodes(v[i], at + "/" + std::to_string(i), out);
}

// Raw text written in place of the node at `pointer` (any text: invalid JSON too).
struct Substitution {
  std::string pointer;
  std::string raw;
  bool active = false;
};

void write_tree(const json& v, const std::string& at, const Substitution& sub, std::string& out) {
  if (sub.active && at == sub.pointer) {
    out += sub.raw;
  } else if (v.is_object()) {
    out += '{';
    bool first = true;
    for (const auto& [key, child] : v.items()) {
      out += first ? "" : ", ";
      first = false;
      out += json(key).dump() + ": ";
      write_tree(child, at + "/" + escape_token(key), sub, out);
    }
    out += '}';
  } else if (v.is_array()) {
    out += '[';
    for (std::size_t i = 0; i < v.size(); ++i) {
      out += i ? ", " : "";
      write_tree(v[i], at + "/" + std::to_string(i), sub, out);
    }
    out += ']';
  } else {
    out += v.dump();
  }
}

const std::vector<std::string>& odd_tokens() {
  static const std::vector<std::string> tokens = {
      "1e999", "-1e999", "1e308", "-1e308", "1e-400", "9223372036854775808", "18446744073709551616",
      "-9223372036854775809", "-1", "-0", "NaN", "nan", "Infinity", "-Infinity", "0x1F", "01", "1.", ".5", "+1", "1e",
      "null", "true", "false", "\"\"", "{}", "[]", "{", "}", "[", "]", ",", ":", "\"", "\\", "\\u0000", "\\ud800",
      "//", "/*", "*/", "\n", "\t", "\xef\xbb\xbf", "\xff", "\xc3", "\xed\xa0\x80", std::string(1, '\0'),
      "\"name\": ", "\"seed\": ", "\"grid\": [{}]"};
  return tokens;
}

// Names the readers know, so that a replaced value is sometimes valid.
const std::vector<std::string>& known_words() {
  static const std::vector<std::string> words = {
      "ddpg", "nfac", "dummy", "none", "ewc", "initialization", "half_cheetah", "point_mass", "humanoid", "thighs",
      "knees", "ankles", "dim0", "dim3", "first_half", "all", "knees.action", "x.state", "fixed_episodes",
      "intrinsic_motivation", "tanh", "ou", "seed", "env.params.max_steps", "transfer.method", "a.b", "", "."};
  return words;
}

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}

  std::size_t below(std::size_t n) { return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_); }
  bool chance(double p) { return std::uniform_real_distribution<double>(0, 1)(rng_) < p; }
  template <class T>
  const T& pick(const std::vector<T>& v) { return v[below(v.size())]; }

  // One to three mutations of `text`, each of its bytes or of its JSON tree; `what` lists them. A mutation that
  // would make the text larger than kMaxInput is left out.
  std::string mutate(std::string text, std::string& what) {
    what.clear();
    for (std::size_t n = 1 + below(3); n-- > 0;) {
      std::string step;
      std::string next = chance(0.55) ? mutate_tree(text, step) : mutate_text(text, step);
      if (next.size() > kMaxInput) continue;
      text = std::move(next);
      what += (what.empty() ? "" : "; ") + step;
    }
    return text;
  }

 private:
  // Valid UTF-8 only: a json holding anything else cannot even be written.
  std::string random_string(std::size_t max) {
    static const std::vector<std::string> pieces = {"a", "Z", "_", ".", "/", "~", " ", "0", "\xc3\xa9", "\xe2\x82\xac",
                                                    "\xf0\x9f\x98\x80", "\"", "\\", "\n", "\x01"};
    std::string s;
    for (std::size_t n = below(max + 1); n-- > 0;) s += pick(pieces);
    return s;
  }

  // Long strings, of 1- to 4-byte characters: an error that quotes one must cut it, and not inside a character.
  std::string long_string() {
    static const std::vector<std::string> chars = {"x", "\xc3\xa9", "\xe2\x82\xac", "\xf0\x9f\x98\x80"};
    static const std::vector<std::size_t> lengths = {79, 80, 81, 82, 99, 100, 101, 199, 200, 201, 1000, 100000};
    const std::string head = chance(0.5) ? "" : std::string(below(4), 'a');
    std::string s = head;
    const std::string& c = pick(chars);
    for (std::size_t n = pick(lengths); n-- > 0;) s += c;
    return s;
  }

  json random_value(int depth = 0) {
    switch (below(depth > 1 ? 8 : 10)) {
      case 0: return nullptr;
      case 1: return chance(0.5);
      case 2: return static_cast<std::int64_t>(rng_());
      case 3: return static_cast<std::int64_t>(below(104)) - 3;
      case 4: return (std::uint64_t{1} << 63) + below(1000);
      case 5: {
        static const std::vector<double> reals = {0.0, -0.0, 0.5, 1e-320, 1.7976931348623157e308, -1e300, 3.25, 1e6};
        return pick(reals);
      }
      case 6: return random_string(12);
      case 7: return pick(known_words());
      case 8: {
        json a = json::array();
        for (std::size_t n = below(4); n-- > 0;) a.push_back(random_value(depth + 1));
        return a;
      }
      default: {
        json o = json::object();
        for (std::size_t n = below(4); n-- > 0;)
          o[chance(0.5) ? pick(known_words()) : random_string(6)] = random_value(depth + 1);
        return o;
      }
    }
  }

  // A value of the same type that a reader may well accept: a number scaled or shifted, a boolean flipped, a
  // known name.
  json nudged(const json& v) {
    if (v.is_boolean()) return !v.get<bool>();
    if (v.is_string()) return pick(known_words());
    static const std::vector<double> factors = {0.0, 0.5, 2.0, -1.0, 10.0};
    if (v.is_number_float()) return v.get<double>() * pick(factors);
    if (v.is_number()) return v.get<std::int64_t>() + static_cast<std::int64_t>(below(5)) - 2;
    return random_value();
  }

  // Nesting near the readers' limit of 100 levels or far past it, closed or not.
  std::string deep_text() {
    const std::size_t n = chance(0.5) ? 100000 : 95 + below(10);
    switch (below(4)) {
      case 0: return std::string(n, '[') + std::string(n, ']');
      case 1: return std::string(n, '[');
      case 2: {
        std::string s;
        for (std::size_t i = 0; i < n; ++i) s += "{\"a\":";
        return s + "1" + std::string(n, '}');
      }
      default: {
        std::string s;
        for (std::size_t i = 0; i < n; ++i) s += i % 2 ? "{\"k\":" : "[";
        for (std::size_t i = n; i-- > 0;) s += i % 2 ? "}" : "]";
        return s;
      }
    }
  }

  // String texts as no JSON writer writes them: bytes that are not UTF-8, a lone surrogate, raw control characters,
  // an escaped NUL, no closing quote.
  std::string odd_string_text() {
    static const std::vector<std::string> texts = {
        "\"\xff\xfe\"", "\"a\xc3\"", "\"\\ud800\"", "\"\\udc00x\"", std::string("\"a\0b\"", 5), "\"\\u0000\"",
        "\"\x01\"", "\"\t\"", "\"unterminated", "'single'", "\"\\x41\"", "\"\xed\xa0\x80\"", "\"\xc0\xaf\""};
    return pick(texts);
  }

  std::string mutate_tree(const std::string& text, std::string& what) {
    json doc;
    try {  // with the readers' own bounds: a mutated text may be deep, which this code must not walk
      doc = protocol::parse_json(text, {"mutator", "", /*comments=*/true});
    } catch (const util::InputError&) {
      return mutate_text(text, what);
    }
    const std::string prefix = text.substr(0, comments_end(text));  // the comments a sweep file may start with
    std::vector<std::string> nodes;
    collect_nodes(doc, "", nodes);
    const std::string at = pick(nodes);
    const json::json_pointer ptr(at);
    Substitution sub{at, "", false};
    switch (below(11)) {
      case 0: doc[ptr] = random_value(); what = "another value at " + at; break;
      case 1: doc[ptr] = nudged(doc[ptr]); what = "a nearby value at " + at; break;
      case 2: sub = {at, pick(odd_tokens()), true}; what = "token " + printable(sub.raw) + " at " + at; break;
      case 3: doc[ptr] = long_string(); what = "a long string at " + at; break;
      case 4: sub = {at, deep_text(), true}; what = "deep nesting at " + at; break;
      case 5: sub = {at, odd_string_text(), true}; what = "string " + printable(sub.raw) + " at " + at; break;
      case 6: {  // a copy of another node, or many copies of it (a few hundred kB at most)
        const json other = doc.at(json::json_pointer(pick(nodes)));
        const std::size_t most = std::min<std::size_t>(2000, 200000 / (other.dump().size() + 1));
        const std::size_t copies = chance(0.8) ? 0 : 1 + below(most);
        doc[ptr] = copies == 0 ? other : json(std::vector<json>(copies, other));
        what = "another node copied to " + at;
        break;
      }
      case 7: {
        if (at.empty()) {
          what = "emptied but for the comments";
          return prefix;
        }
        const json::json_pointer parent = ptr.parent_pointer();
        if (doc[parent].is_object())
          doc[parent].erase(ptr.back());
        else
          doc[parent].erase(std::stoul(ptr.back()));
        what = "deleted " + at;
        break;
      }
      case 8: {  // a key given twice
        if (at.empty() || !doc[ptr.parent_pointer()].is_object()) return mutate_text(text, what);
        sub = {at, doc[ptr].dump() + ", " + json(ptr.back()).dump() + ": " + random_value().dump(), true};
        what = "key " + ptr.back() + " given twice";
        break;
      }
      default: {  // an unknown key in the nearest object
        json::json_pointer obj = ptr;
        while (!obj.empty() && !doc[obj].is_object()) obj = obj.parent_pointer();
        if (!doc[obj].is_object()) return mutate_text(text, what);
        std::string key = chance(0.3) ? long_string() : chance(0.5) ? random_string(8) : pick(known_words()) + "s";
        doc[obj][key] = random_value();
        what = "unknown key " + printable(key, 40) + " in " + obj.to_string();
      }
    }
    std::string out = prefix;
    write_tree(doc, "", sub, out);
    return out;
  }

  std::string mutate_text(std::string s, std::string& what) {
    const std::size_t at = below(s.size() + 1), i = below(s.size());  // a place, and a byte (when there is one)
    const std::size_t len = 1 + below(std::min<std::size_t>(32, s.size() - at + 1));
    const std::string where = " at " + std::to_string(at);
    switch (s.empty() ? 2 : below(10)) {
      case 0: s[i] ^= static_cast<char>(1 << below(8)); what = "bit flipped at " + std::to_string(i); break;
      case 1: s[i] = static_cast<char>(below(256)); what = "byte replaced at " + std::to_string(i); break;
      case 2: s.insert(at, pick(odd_tokens())); what = "inserted " + printable(s.substr(at, 8)) + where; break;
      case 3: s.resize(at); what = "cut" + where; break;
      case 4: s.erase(at, len); what = "deleted " + std::to_string(len) + " bytes" + where; break;
      case 5: s.insert(at, s.substr(at, len)); what = "duplicated " + std::to_string(len) + " bytes" + where; break;
      case 6: std::swap(s[i], s[below(s.size())]); what = "swapped byte " + std::to_string(i); break;
      case 7: {  // bytes that are not UTF-8, and NULs
        std::string bytes(1 + below(8), '\0');
        for (auto& c : bytes) c = static_cast<char>(chance(0.3) ? 0 : 0x80 + below(128));
        s.insert(at, bytes);
        what = "inserted bytes " + printable(bytes) + where;
        break;
      }
      case 8:
        s = chance(0.5) ? std::string() : std::string(below(512), '\0');
        for (auto& c : s) c = static_cast<char>(below(256));
        what = s.empty() ? "emptied" : "random bytes";
        break;
      default: s = pick(odd_tokens()) + s; what = "a token before the text"; break;
    }
    return s;
  }

  std::mt19937_64 rng_;
};

// ---- Judging one reader call.

enum class Verdict { accepted, rejected, defect };

// Accepted when `read` returns; rejected when it throws a util::InputError whose message starts with `source`, is
// short and does not leak nlohmann's text; anything else is a defect, described in `defect`.
Verdict judge(const std::function<void()>& read, const std::string& source, std::string& defect) {
  try {
    read();
    return Verdict::accepted;
  } catch (const util::InputError& e) {
    const std::string what = e.what();
    if (what.size() >= kMaxMessage)
      defect = "an error longer than 2 kB (" + std::to_string(what.size()) + " bytes)";
    else if (what.rfind(source + ": ", 0) != 0)
      defect = "an error that does not start with the file";
    else if (what.find("json.exception") != std::string::npos)
      defect = "nlohmann's text in an error";
    else
      return Verdict::rejected;
    defect += ": " + printable(what, 300);
  } catch (const std::exception& e) {
    defect = std::string("not an InputError but a ") + typeid(e).name() + ": " + printable(e.what(), 300);
  } catch (...) {
    defect = "an exception that is not a std::exception";
  }
  return Verdict::defect;
}

struct Tally {
  std::size_t inputs = 0, accepted = 0, rejected = 0, defects = 0, skipped = 0;
  std::map<std::string, std::size_t> kinds;  // defects by the start of their description

  void count(Verdict v) {
    ++inputs;
    if (v == Verdict::accepted) ++accepted;
    if (v == Verdict::rejected) ++rejected;
  }
  void defect(const std::string& what, std::uint64_t seed, const std::string& mutation, const std::string& input) {
    ++kinds[what.substr(0, what.find(':'))];
    if (++defects <= kMaxReports)
      FAIL_CHECK(what << "\n  input " << inputs << " of seed " << seed << " (" << mutation << "):\n  "
                      << printable(input));
  }
  void print(const char* what, std::uint64_t seed, double seconds) const {
    std::printf("fuzz readers: %zu inputs, %zu accepted, %zu rejected, seed %llu (%s, %zu defects, %zu not run, "
                "%.1f s)\n",
                inputs, accepted, rejected, static_cast<unsigned long long>(seed), what, defects, skipped, seconds);
    for (const auto& [kind, n] : kinds) std::printf("  %zu x %s\n", n, kind.c_str());
    std::fflush(stdout);
  }
};

// ---- The sweep reader.

// Product size of the grid as expand() counts it, saturating.
std::size_t combinations(const sweep::SweepFile& file) {
  std::size_t total = 0;
  const auto times = [](std::size_t a, std::size_t b) {
    return b != 0 && a > std::numeric_limits<std::size_t>::max() / b ? std::numeric_limits<std::size_t>::max() : a * b;
  };
  for (const auto& block : file.grid) {
    const auto* seeds = block.seeds ? &*block.seeds : file.seeds ? &*file.seeds : nullptr;
    std::size_t n = times(std::max<std::size_t>(1, block.plans.options.size()), seeds ? seeds->seeds.size() : 1);
    for (const auto& axis : block.axes) n = times(n, axis.values.size());
    total = std::min(std::numeric_limits<std::size_t>::max() - n, total) + n;
  }
  return total;
}

std::vector<std::string> ids_of(const sweep::Expansion& e) {
  std::vector<std::string> ids;
  for (const auto& job : e.jobs) ids.push_back(job.id);
  return ids;
}

// What an accepted sweep must allow: its jobs read back from their canonical text with the same ids, the JSON
// `sweep expand --json` prints, and (with `reserialise`) the same jobs from the document written anew.
std::string sweep_round_trip(const std::string& path, const sweep::SweepFile& file, const sweep::Expansion& e,
                             bool reserialise) {
  if (e.jobs.empty()) return "a sweep accepted with no job";
  try {
    for (const std::size_t i : {std::size_t{0}, e.jobs.size() / 2, e.jobs.size() - 1}) {
      const auto& job = e.jobs[i];
      const auto spec = protocol::parse_job_spec(protocol::parse_json(job.canonical_text, {"job"}), "job");
      if (!(spec == job.spec) || protocol::job_id(spec) != job.id ||
          protocol::canonical_text(spec) != job.canonical_text || sweep::configuration_id(spec) != job.configuration_id)
        return "job " + job.id + " reads back as another job: " + job.canonical_text;
    }
    (void)sweep::expansion_to_json(file, e).dump(2);
    if (reserialise) {
      const json document = sweep::read_sweep_document(path);
      const auto again = sweep::expand(sweep::parse_sweep(json::parse(document.dump(2)), path));
      if (ids_of(again) != ids_of(e)) return "the sweep written anew expands to other jobs";
    }
  } catch (const std::exception& ex) {
    return std::string("an accepted sweep fails its round trip: ") + ex.what();
  }
  return "";
}

struct SweepOutcome {
  Verdict verdict = Verdict::defect;
  bool expanded = false;
  std::size_t jobs = 0;
  std::string defect;
};

// The sweep reader on the file at `path`: loaded, expanded unless the grid is too large to expand here (but not so
// large that expand() refuses it at once), and, when accepted, the round trip.
SweepOutcome read_sweep(const std::string& path, bool reserialise = false) {
  SweepOutcome o;
  std::optional<sweep::SweepFile> file;
  o.verdict = judge([&] { file = sweep::load_sweep_file(path); }, path, o.defect);
  if (o.verdict != Verdict::accepted) return o;
  const std::size_t n = combinations(*file);
  if (n > kMaxExpanded && n <= sweep::kMaxCombinations) return o;
  std::optional<sweep::Expansion> e;
  o.verdict = judge([&] { e = sweep::expand(*file); }, path, o.defect);
  if (o.verdict != Verdict::accepted) return o;
  o.expanded = true;
  o.jobs = e->jobs.size();
  o.defect = sweep_round_trip(path, *file, *e, reserialise);
  if (!o.defect.empty()) o.verdict = Verdict::defect;
  return o;
}

// ---- The job spec reader.

// What an accepted spec must allow: its canonical text reads back as the same spec with the same id, and the file
// re-serialised (other layout and key order) keeps the id.
std::string spec_round_trip(const std::string& path, const protocol::JobSpec& spec) {
  try {
    const std::string text = protocol::canonical_text(spec);
    const auto again = protocol::parse_job_spec(protocol::parse_json(text, {"canonical"}), "canonical");
    if (!(again == spec) || protocol::job_id(again) != protocol::job_id(spec))
      return "the canonical text reads back as another spec: " + text;
    const json document = protocol::parse_json(util::read_text_file(path, "the job spec"), {path});
    if (protocol::job_id(protocol::parse_job_spec(json::parse(document.dump(4)), path)) != protocol::job_id(spec))
      return "the spec re-serialised has another id";
  } catch (const std::exception& e) {
    return std::string("an accepted spec fails its round trip: ") + e.what();
  }
  return "";
}

struct SpecOutcome {
  Verdict verdict = Verdict::defect;
  std::optional<protocol::JobSpec> spec;
  std::string defect;
};

SpecOutcome read_spec(const std::string& path) {
  SpecOutcome o;
  o.verdict = judge([&] { o.spec = protocol::load_job_spec(path); }, path, o.defect);
  if (o.verdict == Verdict::accepted) o.defect = spec_round_trip(path, *o.spec);
  if (!o.defect.empty()) o.verdict = Verdict::defect;
  return o;
}

// Whether `sprout-worker run` finishes the job within a fraction of a second and succeeds: the dummy agent (never
// failing) on a test env, a small budget.
bool quick(const protocol::JobSpec& s) {
  if (s.algorithm.name != protocol::Algorithm::dummy) return false;
  if (s.env.name != "dummy" && s.env.name != "point_mass") return false;
  const auto& p = s.env.params;
  const double steps = p.count("steps") ? p.at("steps") : p.at("max_steps");
  const double episodes = double(s.budget.learning_episodes) * (1 + s.budget.test_episodes);
  const auto& d = s.algorithm.dummy;
  return episodes * steps <= 20000 && double(d.sleep_ms) * s.budget.learning_episodes <= 200 &&
         (d.fail_at < 0 || d.fail_at >= s.budget.learning_episodes);
}

// ---- The CLIs.

struct Ran {
  int code = -1;  // the exit code, 128 + the signal, or -1 when it ran past the timeout (and was killed)
  std::string out, err;
};

// Runs `args` in `dir` to its end, stdout and stderr kept apart in `logs`; killed after 20 s, so that no child
// outlives the test.
Ran run_bounded(const std::vector<std::string>& args, const std::string& dir, const std::string& logs) {
  const std::string out = logs + "/stdout", err = logs + "/stderr";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addchdir_np(&actions, dir.c_str());
  std::vector<std::string> copy = args;
  std::vector<char*> argv;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const bool spawned = posix_spawn(&pid, copy[0].c_str(), &actions, nullptr, argv.data(), environ) == 0;
  posix_spawn_file_actions_destroy(&actions);
  Ran r;
  if (!spawned) return r;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  int status = 0;
  bool killed = false;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      killed = true;
      break;
    }
    std::this_thread::sleep_for(2ms);
  }
  r.code = killed ? -1 : WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

std::size_t files_in(const std::string& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++n;
  return n;
}

// The in-process fuzz loop: mutated originals through `read` until the budget is spent (and kMinInputs tried).
template <class Read>
Tally fuzz_in_process(const std::vector<Original>& originals, const std::string& path, std::uint64_t seed, Read read) {
  Mutator m(seed);
  Tally t;
  const auto start = std::chrono::steady_clock::now();
  while (t.inputs < kMinInputs || seconds_since(start) < reader_budget().count()) {
    const Original& o = m.pick(originals);
    std::string mutation;
    const std::string input = m.mutate(o.text, mutation);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << input;
    std::string defect;
    const Verdict v = read(path, t.inputs, defect);
    t.count(v);
    if (v == Verdict::defect) t.defect(defect, seed, o.name + ": " + mutation, input);
  }
  return t;
}

}  // namespace

TEST_CASE("fuzz readers: mutated sweep files are read whole or rejected with a short error naming the file",
          "[sweep][fuzz][input]") {
  Cluster dir;
  const std::uint64_t seed = fuzz_seed();
  const auto originals = sweep_originals();
  const std::string path = dir.file("fuzzed-sweep.json");
  for (const auto& o : originals) {  // the starting points are valid, so mutations start from accepted inputs
    std::ofstream(path) << o.text;
    const SweepOutcome r = read_sweep(path, true);
    INFO(o.name << ": " << r.defect);
    REQUIRE(r.verdict == Verdict::accepted);
    REQUIRE(r.expanded);
  }
  const auto start = std::chrono::steady_clock::now();
  std::size_t expanded = 0, jobs = 0;
  const Tally t = fuzz_in_process(originals, path, seed, [&](const std::string& p, std::size_t i, std::string& defect) {
    const SweepOutcome r = read_sweep(p, i % 4 == 0);
    defect = r.defect;
    expanded += r.expanded;
    jobs += r.jobs;
    return r.verdict;
  });
  t.print("sweep files in process", seed, seconds_since(start));
  std::printf("fuzz readers: %zu accepted sweeps expanded to %zu jobs in all\n", expanded, jobs);
  CHECK(t.defects == 0);
  CHECK(expanded > 0);  // both outcomes were reached
  CHECK(t.rejected > 0);
}

TEST_CASE("fuzz readers: mutated job specs are read whole or rejected with a short error naming the file",
          "[protocol][spec][fuzz][input]") {
  Cluster dir;
  const std::uint64_t seed = fuzz_seed() + 1;
  const auto originals = spec_originals();
  const std::string path = dir.file("fuzzed-job.json");
  for (const auto& o : originals) {
    std::ofstream(path) << o.text;
    const SpecOutcome r = read_spec(path);
    INFO(o.name << ": " << r.defect);
    REQUIRE(r.verdict == Verdict::accepted);
  }
  const auto start = std::chrono::steady_clock::now();
  const Tally t = fuzz_in_process(originals, path, seed, [](const std::string& p, std::size_t, std::string& defect) {
    const SpecOutcome r = read_spec(p);
    defect = r.defect;
    return r.verdict;
  });
  t.print("job specs in process", seed, seconds_since(start));
  CHECK(t.defects == 0);
  CHECK(t.accepted > 0);
  CHECK(t.rejected > 0);
}

TEST_CASE("fuzz readers: sprout sweep expand exits 0 or 2 on mutated files, as the reader decides, naming the file",
          "[sweep][fuzz][input]") {
  Cluster dir;
  const std::uint64_t seed = fuzz_seed() + 2;
  const auto originals = sweep_originals();
  const std::string inputs = dir.file("in"), logs = dir.file("logs");
  fs::create_directories(inputs);
  fs::create_directories(logs);
  Mutator m(seed);
  Tally t;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kProcessInputs; ++i) {
    const Original& o = m.pick(originals);
    std::string mutation = "none";
    const std::string input = i % 10 == 0 ? o.text : m.mutate(o.text, mutation);  // some valid ones for certain
    const std::string path = inputs + "/expand-" + std::to_string(i) + ".json";
    std::ofstream(path, std::ios::binary) << input;
    const SweepOutcome expected = read_sweep(path);
    if (expected.verdict == Verdict::defect) {
      t.count(expected.verdict);
      t.defect(expected.defect, seed, o.name + ": " + mutation, input);
      continue;
    }
    if (expected.verdict == Verdict::accepted && !expected.expanded) {
      ++t.skipped;  // a legitimately huge grid: seconds of expansion
      continue;
    }
    const bool as_json = i % 3 == 0;
    std::vector<std::string> args = {SPROUT_CLI_EXE, "sweep", "expand", path};
    if (as_json) args.push_back("--json");
    const Ran r = run_bounded(args, inputs, logs);
    t.count(expected.verdict);
    INFO("input " << i << " of seed " << seed << " (" << o.name << ": " << mutation << "): " << printable(input)
                  << "\nstderr: " << printable(r.err, 600));
    if (expected.verdict == Verdict::accepted) {
      CHECK(r.code == 0);
      if (as_json && r.code == 0)
        CHECK(json::parse(r.out).at("total_jobs") == expected.jobs);
      else
        CHECK_THAT(r.out, Catch::Contains("total jobs: " + std::to_string(expected.jobs)));
    } else {
      CHECK(r.code == 2);
      CHECK_THAT(r.err, Catch::Contains(path));
      CHECK(r.err.size() < kMaxMessage + 100);
      CHECK(r.out.empty());
    }
  }
  t.print("sprout sweep expand", seed, seconds_since(start));
  CHECK(t.defects == 0);
  CHECK(files_in(inputs) == static_cast<std::size_t>(kProcessInputs));  // nothing written beside the inputs
}

TEST_CASE("fuzz readers: sprout-worker run exits 0 or 2 on mutated job specs, as the reader decides, naming the file",
          "[worker][spec][fuzz][input]") {
  Cluster dir;
  const std::uint64_t seed = fuzz_seed() + 3;
  const auto originals = spec_originals();
  const std::string jobs = dir.file("jobs"), logs = dir.file("logs");
  fs::create_directories(jobs);
  fs::create_directories(logs);
  Mutator m(seed);
  Tally t;
  const auto start = std::chrono::steady_clock::now();
  std::size_t written = 0, results = 0;
  for (int i = 0; t.inputs < static_cast<std::size_t>(kProcessInputs) && i < 20 * kProcessInputs; ++i) {
    const Original& o = m.chance(0.6) ? originals.front() : m.pick(originals);  // mostly the quick job
    std::string mutation = "none";
    const std::string input = i % 10 == 0 ? std::string(kQuickJob) : m.mutate(o.text, mutation);
    const std::string name = "job-" + std::to_string(i) + ".json", result = "result-" + std::to_string(i) + ".json";
    std::ofstream(jobs + "/" + name, std::ios::binary) << input;
    ++written;
    const SpecOutcome expected = read_spec(jobs + "/" + name);
    if (expected.verdict == Verdict::defect) {
      t.count(expected.verdict);
      t.defect(expected.defect, seed, o.name + ": " + mutation, input);
      continue;
    }
    if (expected.verdict == Verdict::accepted && !quick(*expected.spec)) {
      ++t.skipped;  // a real training run: minutes
      continue;
    }
    const Ran r = run_bounded({SPROUT_WORKER_EXE, "run", name, "--out", result, "--quiet"}, jobs, logs);
    t.count(expected.verdict);
    INFO("input " << i << " of seed " << seed << " (" << o.name << ": " << mutation << "): " << printable(input)
                  << "\nstderr: " << printable(r.err, 600));
    if (expected.verdict == Verdict::accepted) {
      CHECK(r.code == 0);
      CHECK_NOTHROW(json::parse(slurp(jobs + "/" + result)));
      results += fs::exists(jobs + "/" + result);
    } else {
      CHECK(r.code == 2);
      CHECK_THAT(r.err, Catch::Contains(name));
      CHECK(r.err.size() < kMaxMessage + 100);
      CHECK_FALSE(fs::exists(jobs + "/" + result));
    }
  }
  t.print("sprout-worker run", seed, seconds_since(start));
  CHECK(t.defects == 0);
  CHECK(t.inputs == static_cast<std::size_t>(kProcessInputs));
  CHECK(files_in(jobs) == written + results);  // no temporary file left behind
}

namespace {

std::string repeated(const std::string& piece, std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n; ++i) s += piece;
  return s;
}

// Whether nlohmann can write `text` as a JSON string (a coordinator reply quotes errors so).
bool valid_utf8(const std::string& text) {
  try {
    (void)json(text).dump();
    return true;
  } catch (const json::exception&) {
    return false;
  }
}

struct Regression {
  const char* what;
  bool sweep;          // a sweep file, else a job spec
  json document;
  const char* message; // a part of the error's message
};

}  // namespace

// The defects this fuzzer found, each with an input that triggered it: strings cut inside a UTF-8 character for an
// error's "got" part (nlohmann's type_error escaped the readers), and messages quoting keys, values, limb groups
// and paths whole (hundreds of kB).
TEST_CASE("fuzz readers: the defects the fuzzer found stay fixed", "[sweep][spec][fuzz][input]") {
  const std::string e100 = repeated("\xc3\xa9", 100), x = std::string(100000, 'x');
  const json pm_ewc = {{"env", {{"name", "point_mass"}}}, {"transfer", {{"method", "ewc"}}}};
  json pm_ewc_plan = pm_ewc;
  pm_ewc_plan["development"]["plan"] = {{x}};
  const Regression cases[] = {
      {"a sweep name of 100 two-byte characters", true, {{"name", e100}, {"grid", {json::object()}}}, "bad name"},
      {"an unknown key of 100 two-byte characters", true, {{"name", "n"}, {"grid", {json::object()}}, {e100, 1}},
       "unknown key"},
      {"an env name of 100 two-byte characters", false, {{"env", {{"name", e100}}}}, "unknown env"},
      {"an axis value of 100000 characters", true,
       {{"name", "n"}, {"grid", {{{"axes", {{"algorithm.name", {"ddpg", x}}}}}}}}, "unknown name"},
      {"an unknown key of 100000 characters in the base", true,
       {{"name", "n"}, {"base", {{"env", {{x, 1}}}}}, {"grid", {json::object()}}}, "unknown key"},
      {"a limb group of 100000 characters in the base plan", true,
       {{"name", "n"}, {"base", pm_ewc_plan}, {"grid", {json::object()}}},
       "unknown limb group"},
      {"a limb group of 100000 characters in a job spec", false,
       pm_ewc_plan, "unknown limb group"},
      {"a generated group of 100000 characters", true,
       {{"name", "n"}, {"base", pm_ewc}, {"grid", {{{"plans", {{"generate", {{"groups", {x}}}}}}}}}},
       "unknown limb group"},
      {"set keys of 100000 characters that overlap", true,
       {{"name", "n"}, {"grid", {{{"set", {{x, 1}, {x + ".y", 2}}}}}}}, "overlaps"},
      {"a set key of 100000 characters through a node that is not an object", true,
       {{"name", "n"}, {"base", {{"env", 5}}}, {"grid", {{{"set", {{"env." + x, 1}}}}}}}, "cannot set"},
  };
  Cluster dir;
  const std::string path = dir.file("regression.json");
  for (const Regression& r : cases) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << r.document.dump();
    std::string defect, message;
    const Verdict v = judge(
        [&] {
          try {
            if (r.sweep)
              (void)sweep::expand(sweep::load_sweep_file(path));
            else
              (void)protocol::load_job_spec(path);
          } catch (const util::InputError& e) {
            message = e.what();
            throw;
          }
        },
        path, defect);
    INFO(r.what << ": " << defect << printable(message, 600));
    CHECK(v == Verdict::rejected);
    CHECK_THAT(message, Catch::Contains(r.message));
    CHECK(valid_utf8(message));
  }
}
