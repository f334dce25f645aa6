#include "dotted_key.hpp"

#include <cctype>

#include "sprout/util/error.hpp"

namespace sprout::sweep::detail {

std::vector<std::string> split_dotted_key(const std::string& key, const At& at) {
  std::vector<std::string> segments(1);
  for (char c : key) {
    if (c == '.') {
      segments.emplace_back();
    } else if (std::isalnum(static_cast<unsigned char>(c)) || c == '_') {
      segments.back() += c;
    } else {
      segments.clear();
      break;
    }
  }
  bool ok = !segments.empty();
  for (const auto& s : segments) ok = ok && !s.empty();
  if (!ok)
    fail(at, json(key), "bad dotted key",
         "job spec field names ([A-Za-z0-9_]) joined by dots, e.g. \"env.params.max_steps\"");
  return segments;
}

std::string dotted_to_pointer(const std::string& key) {
  std::string out = "/";
  for (char c : key) out += c == '.' ? '/' : c;
  return out;
}

bool pointer_is_prefix(const std::string& prefix, const std::string& path) {
  if (prefix.size() > path.size() || path.compare(0, prefix.size(), prefix) != 0) return false;
  return path.size() == prefix.size() || path[prefix.size()] == '/';
}

void assign_dotted(json& doc, const std::string& key, const json& value, const At& at) {
  json* node = &doc;
  std::string walked;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key.find('.', start);
    const std::string segment = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (node->is_null()) *node = json::object();
    if (!node->is_object()) {
      const std::string where = walked.empty() ? "/" : util::shorten(walked);  // keys can be any size
      fail(at, *node, "cannot set \"" + util::shorten(key) + "\": the job spec node " + where + " is not an object",
           "an object or null at " + where);
    }
    walked += "/" + segment;
    if (dot == std::string::npos) {
      (*node)[segment] = value;
      return;
    }
    node = &(*node)[segment];
    start = dot + 1;
  }
}

const json* find_pointer(const json& doc, const std::string& pointer) {
  const json* node = &doc;
  std::size_t start = 1;
  if (pointer.empty()) return node;
  while (start <= pointer.size()) {
    const std::size_t slash = pointer.find('/', start);
    std::string segment = pointer.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    // Unescape RFC 6901 (~1 -> /, ~0 -> ~).
    std::string unescaped;
    for (std::size_t i = 0; i < segment.size(); ++i) {
      if (segment[i] == '~' && i + 1 < segment.size()) {
        unescaped.push_back(segment[i + 1] == '1' ? '/' : '~');
        ++i;
      } else {
        unescaped.push_back(segment[i]);
      }
    }
    segment = std::move(unescaped);
    if (node->is_object()) {
      const auto it = node->find(segment);
      if (it == node->end()) return nullptr;
      node = &*it;
    } else if (node->is_array()) {
      if (segment.empty() || segment.size() > 9 || segment.find_first_not_of("0123456789") != std::string::npos)
        return nullptr;
      const std::size_t index = std::stoul(segment);
      if (index >= node->size()) return nullptr;
      node = &(*node)[index];
    } else {
      return nullptr;
    }
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return node;
}

}  // namespace sprout::sweep::detail
