#pragma once
// A small binary archive of typed, named fields, for checkpoints: a running job's whole state at an episode
// boundary. Each class writes its own fields next to their declaration (save(StateWriter&) / load(StateReader&)),
// in the same order it reads them; the reader checks every field's type and name, so a file from other code or
// another job fails on the first field that differs, with the field's path in the error.
//
// The file: magic "SPROUTST", format version (u32), payload size (u64), the payload, the payload's CRC-32C (8 hex
// characters). Numbers are little-endian and reals keep their bits (NaN and -0 included).
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace sprout::util {

inline constexpr std::uint32_t kStateFormatVersion = 1;

class StateWriter {
 public:
  StateWriter();
  void u64(std::string_view name, std::uint64_t value);
  void i64(std::string_view name, std::int64_t value);
  void f64(std::string_view name, double value);
  void flag(std::string_view name, bool value);
  void str(std::string_view name, std::string_view value);
  // A run of reals of one width (float or double), written as their bytes.
  template <class Real>
  void reals(std::string_view name, std::span<const Real> values);
  // Sections nest fields under a name: begin(name) ... end().
  void begin(std::string_view name);
  void end();

  // The payload so far.
  std::string_view payload() const;
  // The whole file (header, payload, checksum), built in place: a replay buffer of hundreds of MB is not copied.
  std::string file() &&;

 private:
  void header(char tag, std::string_view name);
  void raw(const void* data, std::size_t size);
  std::string bytes_;  // a placeholder for the header, then the payload
  int open_sections_ = 0;
};

class StateReader {
 public:
  // Reads a payload; `source` (the file) names it in errors.
  StateReader(std::string payload, std::string source);

  std::uint64_t u64(std::string_view name);
  std::int64_t i64(std::string_view name);
  double f64(std::string_view name);
  bool flag(std::string_view name);
  std::string str(std::string_view name);
  template <class Real>
  std::vector<Real> reals(std::string_view name);
  // Reads exactly out.size() reals into `out` (throws when the field holds another count).
  template <class Real>
  void reals(std::string_view name, std::span<Real> out);
  void begin(std::string_view name);
  void end();
  // Throws unless every byte of the payload was read.
  void finish() const;

  const std::string& source() const { return source_; }
  // Throws util::InputError naming the file and the current field path.
  [[noreturn]] void fail(const std::string& message, const std::string& value = "", const std::string& expected = "") const;

 private:
  void header(char tag, std::string_view name);
  void raw(void* data, std::size_t size);
  std::uint64_t count_of(std::string_view name, std::size_t width);
  std::string field_path(std::string_view name) const;
  std::string payload_, source_;
  std::size_t pos_ = 0;
  std::vector<std::string> sections_;
};

// CRC-32C (Castagnoli) of `data`: the file's checksum.
std::uint32_t crc32c(std::string_view data);

// part.save(out) / part.load(in) inside a section `name`.
template <class Part>
void save_section(StateWriter& out, std::string_view name, const Part& part) {
  out.begin(name);
  part.save(out);
  out.end();
}
template <class Part>
void load_section(StateReader& in, std::string_view name, Part& part) {
  in.begin(name);
  part.load(in);
  in.end();
}

// Writes the writer's file to `path` atomically (write_file_atomically). Throws as write_file_atomically does.
void write_state_file(const std::string& path, StateWriter&& writer);
// Opens a state file: throws util::InputError naming `path` and what is wrong when it cannot be read, is not a
// state file, has another format version, is truncated or fails its checksum.
StateReader read_state_file(const std::string& path);

}  // namespace sprout::util
