// The canonical text of a JSON value (job_json.hpp, PROTOCOL.md "Canonical text"): nlohmann's compact dump,
// except that reals get the shortest round-trip digits (nlohmann's Grisu2 is occasionally one digit longer,
// which a client in another language could not reproduce).
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

#include "sprout/protocol/job_json.hpp"

namespace sprout::protocol {
namespace {

using nlohmann::json;

// Shortest round-trip digits laid out like nlohmann's dump: fixed notation for 1e-5 < |x| < 1e15 (with ".0"
// when integral), else d[.ddd]e±XX with at least two exponent digits.
void append_real(std::string& out, double x) {
  if (!std::isfinite(x)) throw std::invalid_argument("canonical_dump: non-finite real");
  if (std::signbit(x)) out += '-';
  x = std::fabs(x);
  if (x == 0.0) {
    out += "0.0";
    return;
  }
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::scientific);  // d.ddde±XX, shortest
  const std::string sci(buf, r.ptr);
  const auto e = sci.find('e');
  std::string digits;
  for (std::size_t i = 0; i < e; ++i)
    if (sci[i] != '.') digits += sci[i];
  const int k = static_cast<int>(digits.size());
  const int n = std::stoi(sci.substr(e + 1)) + 1;  // position of the decimal point after the first digit
  constexpr int kMinExp = -4, kMaxExp = 15;        // nlohmann: -4 and digits10 of double
  if (k <= n && n <= kMaxExp) {
    out += digits + std::string(n - k, '0') + ".0";
  } else if (0 < n && n <= kMaxExp) {
    out += digits.substr(0, n) + "." + digits.substr(n);
  } else if (kMinExp < n && n <= 0) {
    out += "0." + std::string(-n, '0') + digits;
  } else {
    out += digits.substr(0, 1);
    if (k > 1) out += "." + digits.substr(1);
    const int exponent = n - 1;
    out += exponent < 0 ? "e-" : "e+";
    const std::string magnitude = std::to_string(std::abs(exponent));
    out += (magnitude.size() < 2 ? "0" : "") + magnitude;
  }
}

void append(std::string& out, const json& v) {
  switch (v.type()) {
    case json::value_t::object: {
      out += '{';
      bool first = true;
      for (const auto& [key, value] : v.items()) {  // std::map order: bytewise ascending keys
        if (!first) out += ',';
        first = false;
        out += json(key).dump();
        out += ':';
        append(out, value);
      }
      out += '}';
      break;
    }
    case json::value_t::array: {
      out += '[';
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (i) out += ',';
        append(out, v[i]);
      }
      out += ']';
      break;
    }
    case json::value_t::number_float: append_real(out, v.get<double>()); break;
    default: out += v.dump(); break;  // null, booleans, integers, strings: exactly nlohmann's text
  }
}

}  // namespace

std::string canonical_dump(const json& value) {
  std::string out;
  append(out, value);
  return out;
}

}  // namespace sprout::protocol
