#include "facebooth/core/log.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <atomic>
#include <mutex>
#include <string>

namespace facebooth {
namespace {
std::mutex g_mutex;
std::atomic<spdlog::level::level_enum> g_level{spdlog::level::info};
}  // namespace

std::shared_ptr<spdlog::logger> logger(std::string_view category) {
  std::lock_guard lock(g_mutex);
  const std::string name(category);
  if (auto existing = spdlog::get(name)) return existing;
  auto created = spdlog::stderr_color_mt(name);
  created->set_pattern("[%H:%M:%S.%e] [%n] [%l] %v");
  created->set_level(g_level.load());
  return created;
}

void setLogLevel(spdlog::level::level_enum level) {
  std::lock_guard lock(g_mutex);
  g_level = level;
  spdlog::apply_all([level](const std::shared_ptr<spdlog::logger>& l) { l->set_level(level); });
}

}  // namespace facebooth
