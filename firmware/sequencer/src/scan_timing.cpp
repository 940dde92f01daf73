#include "facebooth/sequencer/scan_timing.hpp"

#include "facebooth/board/json_reader.hpp"

namespace facebooth::sequencer {
namespace {

constexpr std::int64_t kMaxUs = 10'000'000;  // 10 s: no single step of a scan is longer
constexpr int kMaxPatterns = 1000;

}  // namespace

std::string_view placementName(TexturePlacement p) {
  switch (p) {
    case TexturePlacement::After: return "after";
    case TexturePlacement::Before: return "before";
    case TexturePlacement::None: return "none";
  }
  return "unknown";
}

std::string_view projectorName(TextureProjector p) {
  switch (p) {
    case TextureProjector::Off: return "off";
    case TextureProjector::Dark: return "dark";
  }
  return "unknown";
}

Status validate(const ScanTiming& t) {
  auto bad = [](const std::string& field, const std::string& problem) {
    return makeError(Errc::InvalidArgument, "scan timing: " + field + " " + problem);
  };
  if (t.patternCount < 1 || t.patternCount > kMaxPatterns) {
    return bad("pattern_count", "must be in [1, " + std::to_string(kMaxPatterns) + "], is " +
                                    std::to_string(t.patternCount));
  }
  const std::pair<const char*, std::int64_t> positive[] = {
      {"advance_pulse_us", t.advancePulseUs}, {"settle_us", t.settleUs},
      {"trigger_pulse_us", t.triggerPulseUs}, {"exposure_us", t.exposureUs},
      {"texture.exposure_us", t.texture.exposureUs}};
  for (const auto& [name, v] : positive) {
    if (v <= 0 || v > kMaxUs) return bad(name, "must be in [1, " + std::to_string(kMaxUs) + "] µs, is " + std::to_string(v));
  }
  const std::pair<const char*, std::int64_t> nonNegative[] = {
      {"warmup_us", t.warmupUs}, {"readout_us", t.readoutUs},
      {"texture.led_settle_us", t.texture.ledSettleUs}};
  for (const auto& [name, v] : nonNegative) {
    if (v < 0 || v > kMaxUs) return bad(name, "must be in [0, " + std::to_string(kMaxUs) + "] µs, is " + std::to_string(v));
  }
  if (t.advancePulseUs >= t.settleUs) {
    return bad("advance_pulse_us", "(" + std::to_string(t.advancePulseUs) +
                                       ") must be shorter than settle_us (" +
                                       std::to_string(t.settleUs) + ")");
  }
  if (t.triggerPulseUs > t.exposureUs || t.triggerPulseUs > t.texture.exposureUs) {
    return bad("trigger_pulse_us", "(" + std::to_string(t.triggerPulseUs) +
                                       ") must not exceed exposure_us or texture.exposure_us");
  }
  return {};
}

std::int64_t patternPeriodUs(const ScanTiming& t) { return t.settleUs + t.exposureUs + t.readoutUs; }

std::string toJson(const ScanTiming& t) {
  nlohmann::json j = {
      {"format", kScanTimingFormat},
      {"pattern_count", t.patternCount},
      {"warmup_us", t.warmupUs},
      {"advance_pulse_us", t.advancePulseUs},
      {"settle_us", t.settleUs},
      {"trigger_pulse_us", t.triggerPulseUs},
      {"exposure_us", t.exposureUs},
      {"readout_us", t.readoutUs},
      {"texture",
       {{"placement", placementName(t.texture.placement)},
        {"projector", projectorName(t.texture.projector)},
        {"led_settle_us", t.texture.ledSettleUs},
        {"exposure_us", t.texture.exposureUs}}},
  };
  return j.dump(2) + "\n";
}

Result<ScanTiming> parseScanTiming(std::string_view json, const std::string& source) {
  ScanTiming t;
  Status s = board::readJsonConfig(json, source, [&](const board::JsonReader& r) {
    r.allowOnly({"format", "pattern_count", "warmup_us", "advance_pulse_us", "settle_us",
                 "trigger_pulse_us", "exposure_us", "readout_us", "texture"});
    const std::string format = r.string("format");
    if (format != kScanTimingFormat) {
      r.fail("format", "expected \"" + std::string(kScanTimingFormat) + "\", got \"" + format + "\"");
    }
    t.patternCount = static_cast<int>(r.integer("pattern_count", 1, kMaxPatterns, t.patternCount));
    t.warmupUs = r.integer("warmup_us", 0, kMaxUs, t.warmupUs);
    t.advancePulseUs = r.integer("advance_pulse_us", 1, kMaxUs, t.advancePulseUs);
    t.settleUs = r.integer("settle_us", 1, kMaxUs, t.settleUs);
    t.triggerPulseUs = r.integer("trigger_pulse_us", 1, kMaxUs, t.triggerPulseUs);
    t.exposureUs = r.integer("exposure_us", 1, kMaxUs, t.exposureUs);
    t.readoutUs = r.integer("readout_us", 0, kMaxUs, t.readoutUs);
    if (r.has("texture")) {
      const board::JsonReader tex = r.object("texture");
      tex.allowOnly({"placement", "projector", "led_settle_us", "exposure_us"});
      const std::string placement = tex.string("placement", std::string(placementName(t.texture.placement)));
      if (placement == "after") t.texture.placement = TexturePlacement::After;
      else if (placement == "before") t.texture.placement = TexturePlacement::Before;
      else if (placement == "none") t.texture.placement = TexturePlacement::None;
      else tex.fail("placement", "expected \"after\", \"before\" or \"none\", got \"" + placement + "\"");
      const std::string projector = tex.string("projector", std::string(projectorName(t.texture.projector)));
      if (projector == "off") t.texture.projector = TextureProjector::Off;
      else if (projector == "dark") t.texture.projector = TextureProjector::Dark;
      else tex.fail("projector", "expected \"off\" or \"dark\", got \"" + projector + "\"");
      t.texture.ledSettleUs = tex.integer("led_settle_us", 0, kMaxUs, t.texture.ledSettleUs);
      t.texture.exposureUs = tex.integer("exposure_us", 1, kMaxUs, t.texture.exposureUs);
    }
    if (Status v = validate(t); !v) throw board::ConfigProblem(v.error().message);
  });
  if (!s) return s.error();
  return t;
}

Result<ScanTiming> loadScanTiming(const std::filesystem::path& file) {
  auto text = board::readTextFile(file);
  if (!text) return text.error();
  return parseScanTiming(*text, file.string());
}

Status saveScanTiming(const std::filesystem::path& file, const ScanTiming& timing) {
  if (Status v = validate(timing); !v) return v;
  return board::writeTextFile(file, toJson(timing));
}

}  // namespace facebooth::sequencer
