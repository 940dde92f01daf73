#include "facebooth/gpio/line.hpp"

#include <ctime>
#include <set>

namespace facebooth::gpio {

std::string describe(const LineSpec& line) {
  std::string s = "line " + std::to_string(line.offset);
  if (!line.consumer.empty()) s += " (" + line.consumer + ")";
  s += " on " + (line.chip.empty() ? std::string("<no chip>") : line.chip);
  return s;
}

std::int64_t monotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

Status validateRequest(std::span<const LineSpec> lines, std::span<const int> initial) {
  if (lines.empty()) return makeError(Errc::InvalidArgument, "GPIO request with no lines");
  if (initial.size() != lines.size()) {
    return makeError(Errc::InvalidArgument,
                     "GPIO request for " + std::to_string(lines.size()) + " lines with " +
                         std::to_string(initial.size()) + " initial values");
  }
  if (lines.front().chip.empty()) {
    return makeError(Errc::InvalidArgument, describe(lines.front()) + ": no chip given");
  }
  std::set<unsigned> offsets;
  for (const LineSpec& l : lines) {
    if (l.chip != lines.front().chip) {
      return makeError(Errc::InvalidArgument,
                       describe(l) + " and " + describe(lines.front()) +
                           " are on different chips; lines switched in one write must share a chip");
    }
    if (!offsets.insert(l.offset).second) {
      return makeError(Errc::InvalidArgument, describe(l) + " is requested twice in one request");
    }
  }
  return {};
}

}  // namespace facebooth::gpio
