#include "sprout/util/files.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sprout/util/error.hpp"

extern char** environ;

namespace sprout::util {

namespace fs = std::filesystem;

std::string read_text_file(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError("cannot read " + what + ": it is a directory", {path, "", "", "a file"});
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read " + what, {path, "", "", "a readable file"});
  const std::uintmax_t size = fs::is_regular_file(path, ec) ? fs::file_size(path, ec) : 0;
  if (size > 0 && !ec) {  // read in place, without a copy: a checkpoint can be hundreds of MB
    std::string text(size, '\0');
    in.read(text.data(), static_cast<std::streamsize>(size));
    if (in.gcount() == static_cast<std::streamsize>(size) && in.peek() == std::ifstream::traits_type::eof()) return text;
    in.clear();  // the file changed size meanwhile: read it as a stream
    in.seekg(0);
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError("cannot read " + what, {path, "", "", "a readable file"});
  return text.str();
}

void check_output_file(const std::string& path) {
  std::error_code ec;
  const fs::file_status target = fs::status(path, ec);  // through symbolic links
  if (fs::is_directory(target)) throw InputError("the output is a directory", {path, "", "", "a file name"});
  // The rename would replace a device node or a pipe with a regular file.
  if (fs::exists(target) && !fs::is_regular_file(target))
    throw InputError("the output is not a regular file (a device, a pipe or a socket)",
                     {path, "", "", "a regular file or a new file name"});
  const fs::path parent = fs::path(path).parent_path();
  const fs::path dir = parent.empty() ? fs::path(".") : parent;
  if (!fs::is_directory(dir, ec))
    throw InputError("no such directory for the output", {path, "", "", "a file in an existing directory"});
  if (::access(dir.c_str(), W_OK) != 0)
    throw InputError("cannot write in the output's directory", {path, "", "", "a file in a writable directory"});
}

namespace {
// fsync of a file or directory: what the rename publishes is on disk, so a crash leaves the old file or the new one.
bool sync_to_disk(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  ::close(fd);
  return ok;
}
}  // namespace

void write_file_atomically(const std::string& path, const std::string& text, bool owner_only) {
  check_output_file(path);
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError("cannot create the file", {path, "", "", "a path in a writable directory"});
    if (owner_only) ::chmod(tmp.c_str(), 0600);
    out << text;
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw Error("cannot write the file", {path, "", "", "a writable path with free space"});
    }
  }
  if (!sync_to_disk(tmp)) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw Error("cannot write the file (fsync failed)", {path, "", "", "a writable path with free space"});
  }
  fs::rename(tmp, path);
  const fs::path parent = fs::path(path).parent_path();
  sync_to_disk(parent.empty() ? "." : parent.string());  // the rename itself; best effort
}

PrivateTempDir::PrivateTempDir(const std::string& prefix) {
  std::string dir = (fs::temp_directory_path() / (prefix + "-XXXXXX")).string();
  if (::mkdtemp(dir.data()) == nullptr)
    throw Error(std::string("cannot create a temporary directory: ") + std::strerror(errno), {dir, "", "", ""});
  path_ = dir;
}

PrivateTempDir::~PrivateTempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::string find_program(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return "";
  const std::string dirs = path;
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', start), dirs.size());
    const std::string dir = end > start ? dirs.substr(start, end - start) : ".";
    const std::string candidate = dir + "/" + program;
    if (::access(candidate.c_str(), X_OK) == 0 && fs::is_regular_file(candidate)) return candidate;
    start = end + 1;
  }
  return "";
}

bool run_program(const std::string& path, const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (::posix_spawn(&pid, path.c_str(), nullptr, nullptr, argv.data(), environ) != 0) return false;
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid) return false;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

}  // namespace sprout::util
