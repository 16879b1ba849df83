#pragma once
// Named loggers (spdlog) with one format for every process: time, level, component, message.
// Level from the environment variable VANTAGE_LOG_LEVEL (trace, debug, info, warn, error).

#include <memory>
#include <string>

#include <spdlog/spdlog.h>

namespace vantage::logging {

/// The logger for `component` (created on first use, writing to stderr).
std::shared_ptr<spdlog::logger> get(const std::string& component);

}  // namespace vantage::logging
