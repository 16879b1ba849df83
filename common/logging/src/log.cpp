#include "vantage/logging/log.hpp"

#include <cstdlib>
#include <mutex>

#include <spdlog/sinks/stdout_color_sinks.h>

namespace vantage::logging {

std::shared_ptr<spdlog::logger> get(const std::string& component) {
  static std::mutex mutex;
  std::lock_guard lock(mutex);
  if (auto existing = spdlog::get(component)) return existing;
  auto logger = spdlog::stderr_color_mt(component);
  logger->set_pattern("%H:%M:%S.%e %^%-5l%$ [%n] %v");
  const char* level = std::getenv("VANTAGE_LOG_LEVEL");
  logger->set_level(level != nullptr ? spdlog::level::from_str(level) : spdlog::level::info);
  return logger;
}

}  // namespace vantage::logging
