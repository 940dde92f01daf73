// Progress reporting for long work; the CLI prints it on stderr, the service streams it to the UI.
#pragma once

#include <functional>
#include <string_view>

namespace facebooth {

// stage: short name ("render camera 2"); fraction: 0..1 of that stage. Must be cheap and
// thread-safe; may be empty (no reporting).
using ProgressFn = std::function<void(std::string_view stage, double fraction)>;

inline void report(const ProgressFn& fn, std::string_view stage, double fraction) {
  if (fn) fn(stage, fraction);
}

}  // namespace facebooth
