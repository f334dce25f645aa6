#include "sprout/util/log.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "sprout/util/error.hpp"

namespace sprout::util {

void setup_logging(std::string_view level) {
  const auto parsed = spdlog::level::from_str(std::string(level));
  if (parsed == spdlog::level::off && level != "off")
    throw InputError("unknown log level", {"", "--log-level", std::string(level), "trace, debug, info, warn, error or off"});
  auto logger = spdlog::get("sprout");  // a command may raise the level set at start
  if (!logger) logger = spdlog::stderr_color_mt("sprout");
  logger->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  logger->set_level(parsed);
  spdlog::set_default_logger(logger);
}

}  // namespace sprout::util
