// Progress of long steps on stderr, one line per stage and 10 %.
#include "commands.hpp"

#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace facebooth::cli {

ProgressFn stderrProgress(bool quiet) {
  if (quiet) return {};
  auto state = std::make_shared<std::pair<std::mutex, std::map<std::string, int>>>();
  return [state](std::string_view stage, double f) {
    std::lock_guard lock(state->first);
    const int decile = static_cast<int>(f * 10 + 1e-9);
    auto [it, inserted] = state->second.emplace(std::string(stage), -1);
    if (decile == it->second) return;
    it->second = decile;
    std::cerr << "  " << stage << ": " << decile * 10 << " %\n";
  };
}

}  // namespace facebooth::cli
