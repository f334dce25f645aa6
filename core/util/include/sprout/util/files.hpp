#pragma once
// Files and programs for the command lines: whole-file reads with errors that name the file, writes that a reader
// never sees half done, and external programs (the PNG converters) found on PATH.
#include <string>
#include <vector>

namespace sprout::util {

// The file's bytes. Throws util::InputError naming the file and `what` ("the sweep file") when it cannot be read
// or is a directory.
std::string read_text_file(const std::string& path, const std::string& what);

// Throws util::InputError naming `path` unless write_file_atomically could write it: `path` is absent or a regular
// file (never a directory or a device), in an existing directory this process may write to. Commands call it
// before any long work whose result goes there.
void check_output_file(const std::string& path);

// Writes `text` to a temporary file beside `path`, syncs it to disk, then renames it over `path`. `owner_only` creates it with mode
// 0600 (secret keys). Throws util::InputError when check_output_file refuses `path` or the file cannot be created,
// util::Error when writing fails (a full disk); the temporary file is removed either way.
void write_file_atomically(const std::string& path, const std::string& text, bool owner_only = false);

// A fresh directory only this user can enter, under the system's temporary directory, removed with all it holds
// when the object goes. Throws util::Error when it cannot be made.
class PrivateTempDir {
 public:
  explicit PrivateTempDir(const std::string& prefix);  // the directory is PREFIX-XXXXXX
  ~PrivateTempDir();
  PrivateTempDir(const PrivateTempDir&) = delete;
  PrivateTempDir& operator=(const PrivateTempDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// The executable `program` on PATH, or "" when there is none.
std::string find_program(const std::string& program);
// Runs `path` with `args` (args[0] is the program's name) and waits; true when it exits with 0.
bool run_program(const std::string& path, const std::vector<std::string>& args);

}  // namespace sprout::util
