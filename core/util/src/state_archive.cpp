#include "sprout/util/state_archive.hpp"

#include <array>
#include <bit>
#include <cstdio>
#include <cstring>
#include <type_traits>

#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"

namespace sprout::util {

static_assert(std::endian::native == std::endian::little, "state files are little-endian, written as memory is");

namespace {
constexpr std::string_view kMagic = "SPROUTST";
constexpr std::size_t kHeaderSize = kMagic.size() + sizeof(std::uint32_t) + sizeof(std::uint64_t);
constexpr std::size_t kChecksumSize = 8;  // hex CRC-32C

// One tag byte per field type.
constexpr char kU64 = 'u', kI64 = 'i', kF64 = 'r', kFlag = 'b', kStr = 's', kDoubles = 'D', kFloats = 'F',
               kBegin = '{', kEnd = '}';

// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), eight bytes per table round: a checksum against truncation
// and bit rot at about a GB/s, where SHA-256 would take seconds for a full replay buffer.
using CrcTables = std::array<std::array<std::uint32_t, 256>, 8>;

constexpr CrcTables make_crc_tables() {
  CrcTables t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int bit = 0; bit < 8; ++bit) c = (c & 1u) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
    t[0][i] = c;
  }
  for (std::size_t k = 1; k < 8; ++k)
    for (std::size_t i = 0; i < 256; ++i) t[k][i] = (t[k - 1][i] >> 8) ^ t[0][t[k - 1][i] & 0xFFu];
  return t;
}
constexpr CrcTables kCrc = make_crc_tables();

std::uint32_t load32(const unsigned char* p) {
  std::uint32_t v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

template <class Real>
constexpr char reals_tag() {
  static_assert(std::is_same_v<Real, double> || std::is_same_v<Real, float>);
  return std::is_same_v<Real, double> ? kDoubles : kFloats;
}

std::string tag_name(char tag) {
  switch (tag) {
    case kU64: return "u64";
    case kI64: return "i64";
    case kF64: return "f64";
    case kFlag: return "flag";
    case kStr: return "string";
    case kDoubles: return "doubles";
    case kFloats: return "floats";
    case kBegin: return "section";
    case kEnd: return "end of section";
  }
  return "unknown type " + std::to_string(static_cast<unsigned char>(tag));
}
}  // namespace

std::uint32_t crc32c(std::string_view data) {
  std::uint32_t crc = ~0u;
  const auto* p = reinterpret_cast<const unsigned char*>(data.data());
  std::size_t n = data.size();
  for (; n >= 8; n -= 8, p += 8) {
    crc ^= load32(p);
    const std::uint32_t hi = load32(p + 4);
    crc = kCrc[7][crc & 0xFFu] ^ kCrc[6][(crc >> 8) & 0xFFu] ^ kCrc[5][(crc >> 16) & 0xFFu] ^ kCrc[4][crc >> 24] ^
          kCrc[3][hi & 0xFFu] ^ kCrc[2][(hi >> 8) & 0xFFu] ^ kCrc[1][(hi >> 16) & 0xFFu] ^ kCrc[0][hi >> 24];
  }
  for (; n > 0; --n, ++p) crc = (crc >> 8) ^ kCrc[0][(crc ^ *p) & 0xFFu];
  return ~crc;
}

namespace {
std::string checksum_of(std::string_view payload) {
  char hex[9];
  std::snprintf(hex, sizeof hex, "%08x", crc32c(payload));
  return std::string(hex, 8);
}
}  // namespace

// ---- writer

StateWriter::StateWriter() : bytes_(kHeaderSize, '\0') {}

std::string_view StateWriter::payload() const { return std::string_view(bytes_).substr(kHeaderSize); }

std::string StateWriter::file() && {
  const std::string checksum = checksum_of(payload());
  const std::uint32_t version = kStateFormatVersion;
  const std::uint64_t size = bytes_.size() - kHeaderSize;
  char* header = bytes_.data();
  std::memcpy(header, kMagic.data(), kMagic.size());
  std::memcpy(header + kMagic.size(), &version, sizeof version);
  std::memcpy(header + kMagic.size() + sizeof version, &size, sizeof size);
  bytes_.append(checksum);
  return std::move(bytes_);
}

void StateWriter::raw(const void* data, std::size_t size) { bytes_.append(static_cast<const char*>(data), size); }

void StateWriter::header(char tag, std::string_view name) {
  bytes_.push_back(tag);
  const auto length = static_cast<std::uint16_t>(name.size());
  raw(&length, sizeof length);
  raw(name.data(), length);
}

void StateWriter::u64(std::string_view name, std::uint64_t value) {
  header(kU64, name);
  raw(&value, sizeof value);
}

void StateWriter::i64(std::string_view name, std::int64_t value) {
  header(kI64, name);
  raw(&value, sizeof value);
}

void StateWriter::f64(std::string_view name, double value) {
  header(kF64, name);
  raw(&value, sizeof value);
}

void StateWriter::flag(std::string_view name, bool value) {
  header(kFlag, name);
  bytes_.push_back(value ? 1 : 0);
}

void StateWriter::str(std::string_view name, std::string_view value) {
  header(kStr, name);
  const std::uint64_t size = value.size();
  raw(&size, sizeof size);
  raw(value.data(), value.size());
}

template <class Real>
void StateWriter::reals(std::string_view name, std::span<const Real> values) {
  header(reals_tag<Real>(), name);
  const std::uint64_t count = values.size();
  raw(&count, sizeof count);
  raw(values.data(), values.size_bytes());
}
template void StateWriter::reals<double>(std::string_view, std::span<const double>);
template void StateWriter::reals<float>(std::string_view, std::span<const float>);

void StateWriter::begin(std::string_view name) {
  header(kBegin, name);
  ++open_sections_;
}

void StateWriter::end() {
  header(kEnd, "");
  --open_sections_;
}

// ---- reader

StateReader::StateReader(std::string payload, std::string source) : payload_(std::move(payload)), source_(std::move(source)) {}

std::string StateReader::field_path(std::string_view name) const {
  std::string path;
  for (const auto& s : sections_) path.append("/").append(s);
  if (!name.empty()) path.append("/").append(name);
  return path.empty() ? "/" : path;
}

void StateReader::fail(const std::string& message, const std::string& value, const std::string& expected) const {
  throw InputError("checkpoint: " + message, {source_, field_path(""), value, expected});
}

void StateReader::raw(void* data, std::size_t size) {
  if (payload_.size() - pos_ < size) fail("truncated payload", std::to_string(payload_.size()) + " bytes", "more");
  std::memcpy(data, payload_.data() + pos_, size);
  pos_ += size;
}

void StateReader::header(char tag, std::string_view name) {
  char found_tag = 0;
  raw(&found_tag, 1);
  std::uint16_t length = 0;
  raw(&length, sizeof length);
  std::string found(length, '\0');
  raw(found.data(), length);
  if (found_tag != tag || found != name)
    throw InputError("checkpoint: the file's fields differ from this job's state (another algorithm or plan?)",
                     {source_, field_path(name), tag_name(found_tag) + " '" + found + "'",
                      tag_name(tag) + " '" + std::string(name) + "'"});
}

std::uint64_t StateReader::u64(std::string_view name) {
  header(kU64, name);
  std::uint64_t v = 0;
  raw(&v, sizeof v);
  return v;
}

std::int64_t StateReader::i64(std::string_view name) {
  header(kI64, name);
  std::int64_t v = 0;
  raw(&v, sizeof v);
  return v;
}

double StateReader::f64(std::string_view name) {
  header(kF64, name);
  double v = 0;
  raw(&v, sizeof v);
  return v;
}

bool StateReader::flag(std::string_view name) {
  header(kFlag, name);
  char v = 0;
  raw(&v, 1);
  if (v != 0 && v != 1) fail("a flag is neither 0 nor 1", std::to_string(v), "0 or 1");
  return v == 1;
}

std::string StateReader::str(std::string_view name) {
  header(kStr, name);
  std::uint64_t size = 0;
  raw(&size, sizeof size);
  if (size > payload_.size() - pos_) fail("truncated string '" + std::string(name) + "'");
  std::string v(size, '\0');
  raw(v.data(), size);
  return v;
}

std::uint64_t StateReader::count_of(std::string_view name, std::size_t width) {
  std::uint64_t count = 0;
  raw(&count, sizeof count);
  if (count > (payload_.size() - pos_) / width) fail("truncated reals '" + std::string(name) + "'");
  return count;
}

template <class Real>
std::vector<Real> StateReader::reals(std::string_view name) {
  header(reals_tag<Real>(), name);
  std::vector<Real> v(count_of(name, sizeof(Real)));
  raw(v.data(), v.size() * sizeof(Real));
  return v;
}
template std::vector<double> StateReader::reals<double>(std::string_view);
template std::vector<float> StateReader::reals<float>(std::string_view);

template <class Real>
void StateReader::reals(std::string_view name, std::span<Real> out) {
  header(reals_tag<Real>(), name);
  const std::uint64_t count = count_of(name, sizeof(Real));
  if (count != out.size())
    fail("'" + std::string(name) + "' has another size than this job's", std::to_string(count) + " values",
         std::to_string(out.size()));
  raw(out.data(), out.size_bytes());
}
template void StateReader::reals<double>(std::string_view, std::span<double>);
template void StateReader::reals<float>(std::string_view, std::span<float>);

void StateReader::begin(std::string_view name) {
  header(kBegin, name);
  sections_.emplace_back(name);
}

void StateReader::end() {
  header(kEnd, "");
  sections_.pop_back();
}

void StateReader::finish() const {
  if (pos_ != payload_.size())
    fail("unread bytes after the last field", std::to_string(payload_.size() - pos_) + " bytes", "none");
}

// ---- files

void write_state_file(const std::string& path, StateWriter&& writer) {
  write_file_atomically(path, std::move(writer).file());
}

StateReader read_state_file(const std::string& path) {
  std::string bytes = read_text_file(path, "the checkpoint");
  const auto bad = [&](const std::string& message, const std::string& value, const std::string& expected) {
    throw InputError("checkpoint: " + message, {path, "", value, expected});
  };
  if (bytes.size() < kHeaderSize || std::string_view(bytes).substr(0, kMagic.size()) != kMagic)
    bad("not a Sprout state file (or truncated before its header)", std::to_string(bytes.size()) + " bytes",
        "the magic \"SPROUTST\" and a header");
  std::uint32_t version = 0;
  std::memcpy(&version, bytes.data() + kMagic.size(), sizeof version);
  if (version != kStateFormatVersion)
    bad("unsupported state format version", std::to_string(version), std::to_string(kStateFormatVersion));
  std::uint64_t size = 0;
  std::memcpy(&size, bytes.data() + kMagic.size() + sizeof version, sizeof size);
  const std::size_t body = bytes.size() - kHeaderSize;
  if (body < kChecksumSize || body - kChecksumSize != size)
    bad(body < size + kChecksumSize ? "truncated" : "trailing bytes after the checksum",
        std::to_string(bytes.size()) + " bytes", std::to_string(kHeaderSize + size + kChecksumSize) + " bytes");
  const std::string checksum = bytes.substr(kHeaderSize + size);
  bytes.resize(kHeaderSize + size);
  bytes.erase(0, kHeaderSize);
  if (checksum_of(bytes) != checksum) bad("corrupt: the checksum does not match the contents", "", "");
  return StateReader(std::move(bytes), path);
}

}  // namespace sprout::util
