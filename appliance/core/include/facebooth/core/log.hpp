// Logging by category (capture, recon, deform, api, ...). Library code never prints to stdout:
// loggers write to stderr; the CLI's --quiet/--verbose set the level.
#pragma once

#include <spdlog/spdlog.h>

#include <memory>
#include <string_view>

namespace facebooth {

// The logger of one category, created on first use (thread-safe), writing to stderr.
std::shared_ptr<spdlog::logger> logger(std::string_view category);

// Sets the level of every facebooth logger, present and future.
void setLogLevel(spdlog::level::level_enum level);

}  // namespace facebooth
