// The built-in preset's text (presets/paper.json, compiled in by CMake).
#pragma once

namespace facebooth::regions::detail {
extern const char* const kPaperPresetJson;
extern const char* const kPaperPresetFile;  // the source it came from (for error messages)
}  // namespace facebooth::regions::detail
