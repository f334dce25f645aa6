#pragma once
// A small binary archive of typed, named fields, for checkpoints: a running job's whole state at an episode
// boundary. The reader checks every field's type and name, so a file from other code or another job fails on the
// first field that differs, with the field's path in the error.
//
// Each class names its fields once, in one visitor that saving and loading both walk, so a field cannot be saved
// and forgotten on load (or read in another order):
//   template <class Archive, class Self> static void fields(Archive& a, Self& self);  // Self: T, or const T
//   void save(StateWriter& out) const { fields(out, *this); }
//   void load(StateReader& in) { fields(in, *this); }
// a.field(name, x) writes x (StateWriter) or reads into x (StateReader); a.section(name, part) nests part's
// save/load, or a lambda of inline fields, under a name. Self is const on the save path, so saving cannot change
// the object and no const_cast is needed. What a load does beyond reading (check sizes against the job, recompute
// derived state) sits under `if constexpr (Archive::loading)`, kept as small as it can be.
//
// The file: magic "SPROUTST", format version (u32), payload size (u64), the payload, the payload's CRC-32C (8 hex
// characters). Numbers are little-endian and reals keep their bits (NaN and -0 included).
#include <concepts>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace sprout::util {

// 2: the curves of a checkpoint became one string, the partial result's JSON (protocol::to_json).
inline constexpr std::uint32_t kStateFormatVersion = 2;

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

  // The visitor's side (see the top): each type as the reader's field() reads it back.
  static constexpr bool loading = false;
  void field(std::string_view name, std::uint64_t value) { u64(name, value); }
  template <std::signed_integral Int>
  void field(std::string_view name, Int value) { i64(name, value); }
  void field(std::string_view name, bool value) { flag(name, value); }
  template <std::floating_point Real>
  void field(std::string_view name, Real value) { f64(name, value); }
  void field(std::string_view name, std::string_view value) { str(name, value); }
  // Reals as they are; integers as doubles (exact up to 2^53: episodes, stages).
  template <class T>
  void field(std::string_view name, const std::vector<T>& values);
  // A buffer of fixed size (the reader checks the count).
  template <class Real>
  void field(std::string_view name, std::span<Real> values) { reals<std::remove_const_t<Real>>(name, values); }
  // part.save(*this), or part() for a lambda of inline fields, inside section `name`.
  template <class Part>
  void section(std::string_view name, const Part& part);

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

  // The visitor's side (see the top): reads what StateWriter::field wrote into the same variable.
  static constexpr bool loading = true;
  void field(std::string_view name, std::uint64_t& value) { value = u64(name); }
  template <std::signed_integral Int>
  void field(std::string_view name, Int& value) { value = static_cast<Int>(i64(name)); }
  void field(std::string_view name, bool& value) { value = flag(name); }
  template <std::floating_point Real>
  void field(std::string_view name, Real& value) { value = static_cast<Real>(f64(name)); }
  void field(std::string_view name, std::string& value) { value = str(name); }
  // Resized to the count in the file.
  template <class T>
  void field(std::string_view name, std::vector<T>& values);
  // Exactly values.size() reals (throws when the file holds another count).
  template <class Real>
  void field(std::string_view name, std::span<Real> values) { reals<Real>(name, values); }
  template <class Part>
  void section(std::string_view name, Part&& part);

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

template <class T>
void StateWriter::field(std::string_view name, const std::vector<T>& values) {
  if constexpr (std::is_integral_v<T>)
    reals<double>(name, std::vector<double>(values.begin(), values.end()));
  else
    reals<T>(name, values);
}

template <class T>
void StateReader::field(std::string_view name, std::vector<T>& values) {
  if constexpr (std::is_integral_v<T>) {
    const std::vector<double> stored = reals<double>(name);
    values.assign(stored.begin(), stored.end());
  } else {
    values = reals<T>(name);
  }
}

template <class Part>
void StateWriter::section(std::string_view name, const Part& part) {
  begin(name);
  if constexpr (std::invocable<const Part&>)
    part();
  else
    part.save(*this);
  end();
}

template <class Part>
void StateReader::section(std::string_view name, Part&& part) {
  begin(name);
  if constexpr (std::invocable<Part&>)
    part();
  else
    part.load(*this);
  end();
}

// An optional as a presence flag and a value (the value type's default when absent). `Optional` may be const.
template <class Archive, class Optional>
void optional_field(Archive& a, std::string_view flag_name, std::string_view value_name, Optional& value) {
  bool present = value.has_value();
  auto stored = value.value_or(typename std::remove_const_t<Optional>::value_type{});
  a.field(flag_name, present);
  a.field(value_name, stored);
  if constexpr (Archive::loading) value = present ? Optional(std::move(stored)) : std::nullopt;
}

// A flag this job fixes (whether it has EWC, say): written, and on load checked against the job's value.
template <class Archive>
void matching_flag(Archive& a, std::string_view name, bool value, const std::string& mismatch) {
  bool stored = value;
  a.field(name, stored);
  if constexpr (Archive::loading)
    if (stored != value) a.fail(mismatch);
}

// Writes the writer's file to `path` atomically (write_file_atomically). Throws as write_file_atomically does.
void write_state_file(const std::string& path, StateWriter&& writer);
// Opens a state file: throws util::InputError naming `path` and what is wrong when it cannot be read, is not a
// state file, has another format version, is truncated or fails its checksum.
StateReader read_state_file(const std::string& path);

}  // namespace sprout::util
