// ScanTiming: the timing of one scan as data (all µs), loadable from / saveable to JSON.
// The timing diagram it describes is in firmware/README.md ("Timing of one scan").
#pragma once

#include "facebooth/core/result.hpp"

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace facebooth::sequencer {

inline constexpr std::string_view kScanTimingFormat = "facebooth-scan-timing/1";

// When the white-light texture frame is taken.
enum class TexturePlacement {
  After,   // after the last pattern (default: the face has not moved since the patterns began)
  Before,  // before the projector is switched on
  None,    // no texture frame
};
// What the projector does during the texture frame (placement After).
enum class TextureProjector {
  Off,   // projector_enable low during the texture frame (default; works with any projector)
  Dark,  // one more advance, to a black pattern stored after the N patterns; projector stays on
};

std::string_view placementName(TexturePlacement p);
std::string_view projectorName(TextureProjector p);

struct TextureTiming {
  TexturePlacement placement = TexturePlacement::After;
  TextureProjector projector = TextureProjector::Off;
  std::int64_t ledSettleUs = 1000;  // illumination_led on -> light stable, before the trigger (1 ms)
  std::int64_t exposureUs = 4000;   // texture exposure from the trigger's rising edge (4 ms)
};

// One pattern frame: advance pulse -> settle -> ONE trigger edge shared by all cameras ->
// exposure -> readout -> next advance. Times count from the advance's rising edge.
struct ScanTiming {
  int patternCount = 24;              // patterns stored in the projector's sequence memory
  std::int64_t warmupUs = 5000;       // projector_enable on -> first advance (5 ms, lamp/LED stable)
  std::int64_t advancePulseUs = 100;  // projector_advance high time (100 µs)
  std::int64_t settleUs = 2000;       // advance rising edge -> pattern stable (2 ms: DLP switch
                                      // time plus margin); the trigger rises here
  std::int64_t triggerPulseUs = 100;  // camera trigger high time (100 µs; <= exposure)
  std::int64_t exposureUs = 8000;     // camera exposure from the trigger's rising edge (8 ms)
  std::int64_t readoutUs = 12000;     // exposure end -> camera ready for the next trigger (12 ms);
                                      // the projector holds the pattern until then
  TextureTiming texture;
};

// Checks ranges and orderings (counts >= 1, times > 0, advance pulse < settle, trigger pulse
// <= exposure). InvalidArgument naming the field.
Status validate(const ScanTiming& timing);

// Period of one pattern frame (µs): settle + exposure + readout.
std::int64_t patternPeriodUs(const ScanTiming& timing);

// JSON text of the timing (parseScanTiming(toJson(t)) reproduces t).
std::string toJson(const ScanTiming& timing);

// Parses a timing file's text; absent keys keep their defaults, unknown keys are errors.
// Errors: Corrupt (not JSON), InvalidArgument (wrong type/range, unknown key), named by
// `source` and key path.
Result<ScanTiming> parseScanTiming(std::string_view json, const std::string& source);
Result<ScanTiming> loadScanTiming(const std::filesystem::path& file);
Status saveScanTiming(const std::filesystem::path& file, const ScanTiming& timing);

}  // namespace facebooth::sequencer
