#include "reader.hpp"

namespace sprout::sweep::detail {
namespace {
const json& object_or_throw(const json& value, const At& at, const std::string& what) {
  if (!value.is_object()) fail(at, value, std::string("wrong type: ") + type_name(value), "an object (" + what + ")");
  return value;
}
}  // namespace

ObjectReader::ObjectReader(const json& value, At at, std::string what)
    : protocol::detail::ObjectReader(object_or_throw(value, at, what), at, false), what_(std::move(what)) {}

}  // namespace sprout::sweep::detail
