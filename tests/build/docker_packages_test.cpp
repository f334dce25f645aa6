// scripts/packages.txt is the one list of Debian packages: its "#@ docker: STAGE ..." lines tag the packages below
// them with the Docker stages that install them. These tests fail when a stage of docker/coordinator.Dockerfile or
// docker/worker.Dockerfile installs other packages than the ones tagged with the stage's name, and when the
// coordinator image would hold ODE or Eigen (DESIGN.md: `sprout` links neither).
#include <catch2/catch.hpp>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::set<std::string> kStages = {"build", "coordinator", "worker", "none"};

std::string trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return "";
  const auto end = s.find_last_not_of(" \t\r\n");
  return s.substr(begin, end - begin + 1);
}

std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

std::string joined(const std::set<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : " ") + n;
  return out.empty() ? "(none)" : out;
}

// a minus b
std::set<std::string> minus(const std::set<std::string>& a, const std::set<std::string>& b) {
  std::set<std::string> out;
  for (const auto& x : a)
    if (b.count(x) == 0) out.insert(x);
  return out;
}

struct PackageList {
  std::map<std::string, std::set<std::string>> by_stage;  // stage -> packages tagged with it
  std::vector<std::string> problems;                      // "line N: ..." for every malformed line
  int packages = 0;
};

PackageList read_package_list(const fs::path& path) {
  PackageList list;
  std::ifstream in(path);
  if (!in) {
    list.problems.push_back("cannot read " + path.string());
    return list;
  }
  const std::regex marker(R"(^#@\s*docker:(.*)$)");
  // Debian policy 5.6.1: lower case letters, digits, + - . (at least two characters, starting alphanumeric).
  const std::regex package_name(R"(^[a-z0-9][a-z0-9+.-]+$)");
  std::set<std::string> current, seen;
  bool tagged = false;
  std::string raw;
  for (int line_no = 1; std::getline(in, raw); ++line_no) {
    const std::string line = trim(raw);
    const std::string where = "line " + std::to_string(line_no) + ": ";
    std::smatch m;
    if (std::regex_match(line, m, marker)) {
      current.clear();
      for (const auto& stage : words(m[1].str())) {
        if (kStages.count(stage) == 0) list.problems.push_back(where + "unknown stage " + stage);
        current.insert(stage);
      }
      if (current.empty()) list.problems.push_back(where + "a docker: line without a stage");
      if (current.count("none") == 1 && current.size() > 1)
        list.problems.push_back(where + "none together with a stage");
      tagged = true;
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    // scripts/install-deps reads a whole line as one package name.
    if (!std::regex_match(line, package_name)) {
      list.problems.push_back(where + "not one package name: " + line);
      continue;
    }
    if (!tagged) list.problems.push_back(where + line + " comes before any #@ docker: line");
    if (!seen.insert(line).second) list.problems.push_back(where + line + " is listed twice");
    ++list.packages;
    for (const auto& stage : current) list.by_stage[stage].insert(line);
  }
  return list;
}

struct Stage {
  std::string name;   // the AS name, lower case
  std::string image;  // the FROM image
  std::set<std::string> installed;
  std::vector<std::string> copied_from_build;  // the sources of COPY --from=... instructions
};

struct Dockerfile {
  std::vector<Stage> stages;
  std::vector<std::string> instructions;  // every logical instruction, continuations joined
  std::vector<std::string> problems;
};

// Joins continuation lines (a trailing backslash) and drops comment lines, as Docker does; then collects per stage
// the packages of every apt-get install.
Dockerfile read_dockerfile(const fs::path& path) {
  Dockerfile d;
  std::ifstream in(path);
  if (!in) {
    d.problems.push_back("cannot read " + path.string());
    return d;
  }
  std::string raw, pending;
  int start_line = 0;
  std::vector<std::pair<int, std::string>> logical;
  for (int line_no = 1; std::getline(in, raw); ++line_no) {
    std::string line = trim(raw);
    if (!line.empty() && line[0] == '#') continue;  // a comment (also inside a continued instruction)
    if (line.empty() && pending.empty()) continue;
    if (pending.empty()) start_line = line_no;
    const bool continues = !line.empty() && line.back() == '\\';
    if (continues) line.pop_back();
    pending += line + " ";
    if (!continues) {
      logical.emplace_back(start_line, trim(pending));
      pending.clear();
    }
  }
  if (!trim(pending).empty()) logical.emplace_back(start_line, trim(pending));

  const std::regex from_re(R"(^FROM\s+(?:--platform=\S+\s+)?(\S+)(?:\s+AS\s+(\S+))?\s*$)", std::regex::icase);
  const std::regex run_re(R"(^RUN\s)", std::regex::icase);
  const std::regex copy_from_re(R"(^COPY\s+(?:--\S+\s+)*--from=\S+\s+(.*)$)", std::regex::icase);
  // apt-get [options] install ARGS, up to the end of that shell command.
  const std::regex install_re(R"(\bapt-get((?:\s+-\S+)*)\s+install\b([^&;|)]*))");
  const std::regex other_installer_re(R"(\b(apt|aptitude)\s+(?:-\S+\s+)*install\b|\bdpkg\s+(-i|--install)\b)");
  for (const auto& [line_no, text] : logical) {
    const std::string where = path.filename().string() + ":" + std::to_string(line_no) + ": ";
    d.instructions.push_back(text);
    std::smatch m;
    if (std::regex_match(text, m, from_re)) {
      Stage s;
      s.image = m[1].str();
      for (const char c : m[2].str()) s.name += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (s.name.empty()) d.problems.push_back(where + "a stage without an AS name");
      d.stages.push_back(s);
      continue;
    }
    if (d.stages.empty()) continue;  // ARG before FROM
    Stage& stage = d.stages.back();
    if (std::regex_search(text, m, copy_from_re)) {
      const auto parts = words(m[1].str());
      for (std::size_t i = 0; i + 1 < parts.size(); ++i)  // every word but the destination, less flags
        if (parts[i].rfind("--", 0) != 0) stage.copied_from_build.push_back(parts[i]);
    }
    if (!std::regex_search(text, run_re)) continue;
    if (std::regex_search(text, other_installer_re))
      d.problems.push_back(where + "installs packages other than with apt-get install");
    for (std::sregex_iterator it(text.begin(), text.end(), install_re), end; it != end; ++it) {
      const std::string options = (*it)[1].str();
      bool no_recommends = options.find("--no-install-recommends") != std::string::npos;
      for (const auto& arg : words((*it)[2].str())) {
        if (arg == "--no-install-recommends") no_recommends = true;
        if (arg[0] == '-') continue;
        if (arg.find('$') != std::string::npos || arg.find('`') != std::string::npos) {
          d.problems.push_back(where + "a package list this test cannot read: " + arg);
          continue;
        }
        const std::string name = arg.substr(0, arg.find('='));  // a version pin: name=version
        if (!stage.installed.insert(name).second) d.problems.push_back(where + name + " installed twice");
      }
      if (!no_recommends) d.problems.push_back(where + "apt-get install without --no-install-recommends");
    }
  }
  return d;
}

const fs::path kRoot = SPROUT_SOURCE_DIR;

}  // namespace

TEST_CASE("scripts/packages.txt tags every package with its Docker stages", "[build]") {
  PackageList list = read_package_list(kRoot / "scripts" / "packages.txt");
  for (const auto& p : list.problems) FAIL_CHECK("scripts/packages.txt " << p);
  CHECK(list.packages > 10);
  for (const char* stage : {"build", "coordinator", "worker"}) {
    INFO("stage " << stage);
    CHECK(!list.by_stage[stage].empty());
  }
}

TEST_CASE("each Dockerfile stage installs exactly the packages tagged for it in scripts/packages.txt", "[build]") {
  PackageList list = read_package_list(kRoot / "scripts" / "packages.txt");
  REQUIRE(list.problems.empty());
  // Dockerfile -> its stages, in order; the last one is the image.
  const std::map<std::string, std::vector<std::string>> expected = {
      {"coordinator.Dockerfile", {"build", "coordinator"}}, {"worker.Dockerfile", {"build", "worker"}}};
  const std::regex bookworm(R"(^debian:(12|bookworm)(-slim)?(@sha256:[0-9a-f]{64})?$)");
  for (const auto& [file, stage_names] : expected) {
    const Dockerfile d = read_dockerfile(kRoot / "docker" / file);
    for (const auto& p : d.problems) FAIL_CHECK(p);
    std::vector<std::string> names;
    for (const auto& s : d.stages) names.push_back(s.name);
    INFO(file << " has the stages " << joined(std::set<std::string>(names.begin(), names.end())));
    REQUIRE(names == stage_names);
    for (const auto& stage : d.stages) {
      const std::set<std::string>& listed = list.by_stage[stage.name];
      INFO(file << ", stage " << stage.name << " (FROM " << stage.image << ")\n  installed, not tagged "
                << stage.name << " in scripts/packages.txt: " << joined(minus(stage.installed, listed))
                << "\n  tagged " << stage.name << ", not installed: " << joined(minus(listed, stage.installed)));
      CHECK(stage.installed == listed);
      // The package names are Debian 12's.
      CHECK(std::regex_match(stage.image, bookworm));
    }
  }
}

TEST_CASE("the coordinator image holds no ODE or Eigen and the worker image no SQLite", "[build]") {
  PackageList list = read_package_list(kRoot / "scripts" / "packages.txt");
  REQUIRE(list.problems.empty());
  const Dockerfile coordinator = read_dockerfile(kRoot / "docker" / "coordinator.Dockerfile");
  const Dockerfile worker = read_dockerfile(kRoot / "docker" / "worker.Dockerfile");
  REQUIRE(!coordinator.stages.empty());
  REQUIRE(!worker.stages.empty());
  const Stage& coordinator_image = coordinator.stages.back();
  const Stage& worker_image = worker.stages.back();

  // libode*, libccd* (ODE's collision library) and anything Eigen.
  const std::regex physics(R"(^lib(ode|ccd)([0-9]|-|$)|eigen)");
  const auto coordinator_check = [&physics](const std::set<std::string>& names, const char* where) {
    for (const auto& name : names) {
      INFO(where << ": coordinator runtime package " << name);
      CHECK_FALSE(std::regex_search(name, physics));
    }
  };
  coordinator_check(coordinator_image.installed, "docker/coordinator.Dockerfile");
  coordinator_check(list.by_stage["coordinator"], "scripts/packages.txt");
  const auto worker_check = [](const std::set<std::string>& names, const char* where) {
    for (const auto& name : names) {
      INFO(where << ": worker runtime package " << name);
      CHECK(name.find("sqlite") == std::string::npos);
    }
  };
  worker_check(worker_image.installed, "docker/worker.Dockerfile");
  worker_check(list.by_stage["worker"], "scripts/packages.txt");
  // Neither runtime stage installs a -dev package, and each copies in only its own executable.
  for (const Stage* s : {&coordinator_image, &worker_image})
    for (const auto& name : s->installed) {
      INFO("runtime stage " << s->name << " installs " << name);
      CHECK(name.find("-dev") == std::string::npos);
    }
  for (const auto& source : coordinator_image.copied_from_build) {
    INFO("the coordinator image copies " << source);
    CHECK(source.find("sprout-worker") == std::string::npos);
  }
  CHECK(!coordinator_image.copied_from_build.empty());
  CHECK(!worker_image.copied_from_build.empty());
}

TEST_CASE("the Dockerfiles pass SPROUT_ISA as a build argument to a Release build without tests", "[build]") {
  for (const char* file : {"coordinator.Dockerfile", "worker.Dockerfile"}) {
    const Dockerfile d = read_dockerfile(kRoot / "docker" / file);
    bool arg = false, cmake = false;
    for (const auto& text : d.instructions) {
      if (std::regex_search(text, std::regex(R"(^ARG\s+SPROUT_ISA(=|\s|$))"))) arg = true;
      if (text.find("cmake -S") != std::string::npos) {
        INFO(file << ": " << text);
        CHECK(std::regex_search(text, std::regex(R"(-DSPROUT_ISA="?\$\{?SPROUT_ISA\b)")));
        CHECK(text.find("-DCMAKE_BUILD_TYPE=Release") != std::string::npos);
        CHECK(text.find("-DSPROUT_BUILD_TESTS=OFF") != std::string::npos);
        CHECK(text.find("-DSPROUT_BUILD_BENCH=OFF") != std::string::npos);
        cmake = true;
      }
    }
    INFO(file);
    CHECK(arg);
    CHECK(cmake);
  }
}
