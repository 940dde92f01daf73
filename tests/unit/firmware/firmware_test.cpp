// Unit tests of the firmware modules that need no timing: mock chip, gpiod error paths, board
// files, scan timing, schedule(), jitter statistics and the report JSON.
#include "facebooth/board/board_config.hpp"
#include "facebooth/gpio/gpiod_backend.hpp"
#include "facebooth/gpio/mock_chip.hpp"
#include "facebooth/sequencer/report_json.hpp"
#include "facebooth/sequencer/schedule.hpp"
#include "facebooth/sequencer/sequencer.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace facebooth {
namespace {

using gpio::LineSpec;
using namespace std::chrono_literals;

const std::string kBoards = std::string(FACEBOOTH_SOURCE_DIR) + "/firmware/board/boards/";

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

// ---------------------------------------------------------------- mock chip

TEST(MockChip, RecordsEdgesOfOneWriteWithOneIdAndTimestamp) {
  gpio::MockBackend backend;
  auto chip = backend.addChip("mockchip", 8);
  const std::vector<LineSpec> lines = {{"mockchip", 2, false, "a"}, {"mockchip", 3, true, "b"},
                                       {"mockchip", 4, false, "c"}};
  auto g = backend.requestOutputs(lines, std::vector<int>{0, 0, 0});
  ASSERT_TRUE(g.ok()) << g.error().what();
  // Active-low line 3 goes electrically high at request time (logical 0).
  EXPECT_EQ(chip->level(3), 1);
  EXPECT_EQ(chip->holder(3), "b");
  chip->clearEdges();
  std::vector<gpio::Edge> seen;
  const int id = chip->addObserver([&](const gpio::Edge& e) { seen.push_back(e); });
  auto t = (*g)->set(std::vector<int>{1, 1, 1});
  ASSERT_TRUE(t.ok());
  const auto edges = chip->edges();
  ASSERT_EQ(edges.size(), 3u);
  for (const auto& e : edges) {
    EXPECT_EQ(e.write, edges[0].write);
    EXPECT_EQ(e.tNs, *t);
    EXPECT_EQ(e.value, 1);
  }
  EXPECT_EQ(edges[1].level, 0);
  EXPECT_EQ(edges[1].consumer, "b");
  EXPECT_EQ(seen.size(), 3u);
  // Rewriting the same values is no edge.
  ASSERT_TRUE((*g)->set(std::vector<int>{1, 1, 1}).ok());
  EXPECT_EQ(chip->edges().size(), 3u);
  chip->removeObserver(id);
  ASSERT_TRUE((*g)->set(std::vector<int>{0, 1, 1}).ok());
  EXPECT_EQ(seen.size(), 3u);
  auto back = (*g)->get();
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, (std::vector<int>{0, 1, 1}));
  EXPECT_FALSE((*g)->set(std::vector<int>{1}).ok());
  (*g)->release();
  EXPECT_EQ(chip->holder(2), "");
  EXPECT_EQ((*g)->set(std::vector<int>{0, 0, 0}).error().code, Errc::InvalidArgument);
}

TEST(MockChip, RequestErrorsNameLineChipAndHolder) {
  gpio::MockBackend backend;
  auto chip = backend.addChip("mockchip", 4);
  const LineSpec a{"mockchip", 1, false, "cam_left_trigger"};
  const int zero = 0;
  auto first = backend.requestOutputs({&a, 1}, {&zero, 1});
  ASSERT_TRUE(first.ok());
  const LineSpec again{"mockchip", 1, false, "other"};
  auto busy = backend.requestOutputs({&again, 1}, {&zero, 1});
  ASSERT_FALSE(busy.ok());
  EXPECT_EQ(busy.error().code, Errc::Busy);
  EXPECT_EQ(busy.error().message, "line 1 (other) on mockchip is in use by cam_left_trigger");

  chip->setBusy(2, "pigpiod");
  const LineSpec b{"mockchip", 2, false, "projector_enable"};
  auto foreign = backend.requestOutputs({&b, 1}, {&zero, 1});
  ASSERT_FALSE(foreign.ok());
  EXPECT_EQ(foreign.error().message, "line 2 (projector_enable) on mockchip is in use by pigpiod");
  chip->releaseBusy(2);
  EXPECT_TRUE(backend.requestOutputs({&b, 1}, {&zero, 1}).ok());

  const LineSpec far{"mockchip", 9, false, "x"};
  auto range = backend.requestOutputs({&far, 1}, {&zero, 1});
  EXPECT_EQ(range.error().code, Errc::InvalidArgument);
  EXPECT_TRUE(contains(range.error().message, "the chip has 4 lines"));

  const LineSpec elsewhere{"nochip", 0, false, "x"};
  auto missing = backend.requestOutputs({&elsewhere, 1}, {&zero, 1});
  EXPECT_EQ(missing.error().code, Errc::NotFound);
  EXPECT_TRUE(contains(missing.error().message, "'nochip' not found"));
  backend.removeChip("mockchip");
  const LineSpec c{"mockchip", 3, false, "x"};
  EXPECT_EQ(backend.requestOutputs({&c, 1}, {&zero, 1}).error().code, Errc::NotFound);
}

TEST(MockChip, InjectedFailureIsOneShotAndChangesNoLine) {
  gpio::MockBackend backend;
  auto chip = backend.addChip("m", 2);
  const std::vector<LineSpec> lines = {{"m", 0, false, "a"}, {"m", 1, false, "b"}};
  auto g = backend.requestOutputs(lines, std::vector<int>{0, 0});
  ASSERT_TRUE(g.ok());
  chip->failOnEdge(1, 2);  // the second edge of line 1 from now
  ASSERT_TRUE((*g)->set(std::vector<int>{1, 1}).ok());
  auto failed = (*g)->set(std::vector<int>{0, 0});
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.error().code, Errc::Io);
  EXPECT_TRUE(contains(failed.error().message, "line 1 (b) on m"));
  EXPECT_EQ(chip->level(0), 1);  // the failing bulk write changed nothing
  EXPECT_TRUE((*g)->set(std::vector<int>{0, 0}).ok());
  EXPECT_EQ(chip->level(0), 0);
}

TEST(MockChip, InjectedDelayMakesTheTimestampLate) {
  gpio::MockBackend backend;
  auto chip = backend.addChip("m", 1);
  const LineSpec l{"m", 0, false, "a"};
  const int zero = 0;
  auto g = backend.requestOutputs({&l, 1}, {&zero, 1});
  ASSERT_TRUE(g.ok());
  chip->delayOnEdge(0, 1, 20ms);
  const std::int64_t before = gpio::monotonicNs();
  auto t = (*g)->set(std::vector<int>{1});
  ASSERT_TRUE(t.ok());
  EXPECT_GE(*t - before, 20'000'000);
}

TEST(GpioRequest, ValidationCatchesMixedChipsAndDuplicates) {
  const std::vector<LineSpec> mixed = {{"a", 0, false, "x"}, {"b", 1, false, "y"}};
  auto s = gpio::validateRequest(mixed, std::vector<int>{0, 0});
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(contains(s.error().message, "different chips"));
  const std::vector<LineSpec> dup = {{"a", 3, false, "x"}, {"a", 3, false, "y"}};
  EXPECT_FALSE(gpio::validateRequest(dup, std::vector<int>{0, 0}).ok());
  EXPECT_FALSE(gpio::validateRequest({}, {}).ok());
  EXPECT_FALSE(gpio::validateRequest(dup, std::vector<int>{0}).ok());
}

// ---------------------------------------------------------------- gpiod backend (no hardware)

TEST(GpiodBackend, MissingChipIsNotFoundAndNamed) {
  gpio::GpiodBackend backend;
  const LineSpec l{"facebooth-no-such-chip", 17, false, "cam_left_trigger"};
  const int zero = 0;
  auto g = backend.requestOutputs({&l, 1}, {&zero, 1});
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error().code, Errc::NotFound);
  EXPECT_TRUE(contains(g.error().message, "GPIO chip 'facebooth-no-such-chip' not found"));
  auto path = backend.requestOutputs(std::vector<LineSpec>{{"/dev/gpiochip-facebooth-none", 0, false, "x"}},
                                     std::vector<int>{0});
  EXPECT_EQ(path.error().code, Errc::NotFound);
  EXPECT_EQ(gpio::chipLabel("facebooth-no-such-chip").error().code, Errc::NotFound);
  EXPECT_EQ(gpio::chipLineCount("facebooth-no-such-chip").error().code, Errc::NotFound);
}

TEST(GpiodBackend, NonChipFileIsNotAChip) {
  gpio::GpiodBackend backend;
  auto g = backend.requestOutputs(std::vector<LineSpec>{{"/dev/null", 0, false, "x"}}, std::vector<int>{0});
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error().code, Errc::NotFound) << g.error().what();
  EXPECT_TRUE(contains(g.error().message, "/dev/null")) << g.error().what();
}

TEST(GpiodBackend, BadRequestsFailBeforeTouchingTheKernel) {
  gpio::GpiodBackend backend;
  const std::vector<LineSpec> mixed = {{"gpiochip0", 0, false, "x"}, {"gpiochip1", 1, false, "y"}};
  EXPECT_EQ(backend.requestOutputs(mixed, std::vector<int>{0, 0}).error().code, Errc::InvalidArgument);
  EXPECT_EQ(backend.name(), "gpiod");
}

// ---------------------------------------------------------------- board files

const char* kGoodBoard = R"({
  "format": "facebooth-board/1", "name": "test",
  "lines": {
    "projector_enable": {"chip": "c", "offset": 0},
    "projector_advance": {"chip": "c", "offset": 1},
    "camera_trigger": {"chip": "c", "offset": 2},
    "illumination_led": {"chip": "c", "offset": 3, "active_low": true}
  }
})";

std::string withReplaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(BoardConfig, ShippedBoardsParse) {
  auto rpi = board::loadBoard(kBoards + "rpi5.json");
  ASSERT_TRUE(rpi.ok()) << rpi.error().what();
  EXPECT_EQ(rpi->name, "raspberry-pi-5");
  ASSERT_EQ(rpi->cameraTriggers.size(), 3u);
  EXPECT_EQ(rpi->cameraTriggers[1].consumer, "cam_centre_trigger");
  EXPECT_EQ(rpi->cameraTriggers[1].offset, 23u);
  EXPECT_TRUE(rpi->illuminationLed.activeLow);
  auto mock = board::loadBoard(kBoards + "mock.json");
  ASSERT_TRUE(mock.ok()) << mock.error().what();
  EXPECT_EQ(mock->projectorEnable.chip, "facebooth-mock");
  EXPECT_EQ(mock->allLines().size(), 6u);
}

TEST(BoardConfig, SharedTriggerLineAndDefaults) {
  auto b = board::parseBoard(kGoodBoard, "test.json");
  ASSERT_TRUE(b.ok()) << b.error().what();
  ASSERT_EQ(b->cameraTriggers.size(), 1u);
  EXPECT_EQ(b->cameraTriggers[0].consumer, "camera_trigger");
  EXPECT_EQ(b->projectorEnable.consumer, "projector_enable");
  EXPECT_EQ(b->tolerances.maxLatenessUs, 1000);
  EXPECT_TRUE(b->illuminationLed.activeLow);
  EXPECT_FALSE(b->projectorAdvance.activeLow);
}

TEST(BoardConfig, RoundTripThroughJson) {
  auto rpi = board::loadBoard(kBoards + "rpi5.json");
  ASSERT_TRUE(rpi.ok());
  auto again = board::parseBoard(board::toJson(*rpi), "roundtrip");
  ASSERT_TRUE(again.ok()) << again.error().what();
  const auto a = rpi->allLines();
  const auto b = again->allLines();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].chip, b[i].chip);
    EXPECT_EQ(a[i].offset, b[i].offset);
    EXPECT_EQ(a[i].activeLow, b[i].activeLow);
    EXPECT_EQ(a[i].consumer, b[i].consumer);
  }
  EXPECT_EQ(again->tolerances.maxLatenessUs, rpi->tolerances.maxLatenessUs);
  EXPECT_EQ(again->description, rpi->description);
}

struct BadBoard {
  const char* name;
  std::string text;
  Errc code;
  std::string expect;  // substring of the message
};

TEST(BoardConfig, ClearErrorsNameFileAndKey) {
  const std::string g = kGoodBoard;
  const std::vector<BadBoard> cases = {
      {"missing role", withReplaced(g, R"("projector_advance": {"chip": "c", "offset": 1},)", ""),
       Errc::InvalidArgument, "b.json: lines.projector_advance: missing"},
      {"wrong type", withReplaced(g, R"("offset": 1)", R"("offset": "1")"), Errc::InvalidArgument,
       "b.json: lines.projector_advance.offset: expected an integer in [0, 4095], got the string \"1\""},
      {"negative offset", withReplaced(g, R"("offset": 1)", R"("offset": -1)"), Errc::InvalidArgument,
       "lines.projector_advance.offset: expected an integer in [0, 4095], got -1"},
      {"duplicate offset", withReplaced(g, R"("offset": 1)", R"("offset": 0)"), Errc::InvalidArgument,
       "projector_advance uses line 0 (projector_advance) on c, already used by projector_enable"},
      {"unknown role", withReplaced(g, R"("lines": {)", R"("lines": {"projector_focus": {"chip": "c", "offset": 9},)"),
       Errc::InvalidArgument, "b.json: lines.projector_focus: unknown key"},
      {"unknown line key", withReplaced(g, R"("offset": 1)", R"("offset": 1, "ofset": 2)"),
       Errc::InvalidArgument, "lines.projector_advance.ofset: unknown key"},
      {"bool type", withReplaced(g, R"("active_low": true)", R"("active_low": "yes")"),
       Errc::InvalidArgument, "lines.illumination_led.active_low: expected true or false"},
      {"wrong format", withReplaced(g, "facebooth-board/1", "facebooth-board/9"), Errc::InvalidArgument,
       "format: expected \"facebooth-board/1\""},
      {"no json", "{ \"format\": ", Errc::Corrupt, "b.json: not valid JSON"},
      {"not an object", "[1, 2]", Errc::InvalidArgument, "top level: expected an object"},
      {"empty trigger list",
       withReplaced(g, R"("camera_trigger": {"chip": "c", "offset": 2})", R"("camera_trigger": [])"),
       Errc::InvalidArgument, "lines.camera_trigger: empty list"},
      {"trigger type", withReplaced(g, R"("camera_trigger": {"chip": "c", "offset": 2})", R"("camera_trigger": 2)"),
       Errc::InvalidArgument, "lines.camera_trigger: expected an object (one shared line) or an array"},
      {"triggers on two chips",
       withReplaced(g, R"("camera_trigger": {"chip": "c", "offset": 2})",
                    R"("camera_trigger": [{"camera": "left", "chip": "c", "offset": 2},
                                          {"camera": "right", "chip": "d", "offset": 2}])"),
       Errc::InvalidArgument, "all trigger lines must share one chip"},
      {"trigger item path",
       withReplaced(g, R"("camera_trigger": {"chip": "c", "offset": 2})",
                    R"("camera_trigger": [{"camera": "left", "chip": "c", "offset": 2}, {"chip": "c"}])"),
       Errc::InvalidArgument, "lines.camera_trigger[1].offset: missing"},
      {"tolerance", withReplaced(g, R"("name": "test",)", R"("name": "test", "tolerances": {"max_lateness_us": 0},)"),
       Errc::InvalidArgument, "tolerances.max_lateness_us: expected an integer in [1, 10000000], got 0"},
  };
  for (const BadBoard& c : cases) {
    auto b = board::parseBoard(c.text, "b.json");
    ASSERT_FALSE(b.ok()) << c.name;
    EXPECT_EQ(b.error().code, c.code) << c.name << ": " << b.error().what();
    EXPECT_TRUE(contains(b.error().message, c.expect)) << c.name << ": " << b.error().message;
  }
}

TEST(BoardConfig, MissingFileIsNotFound) {
  auto b = board::loadBoard("/nonexistent/facebooth/board.json");
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.error().code, Errc::NotFound);
  EXPECT_TRUE(contains(b.error().message, "/nonexistent/facebooth/board.json"));
}

// ---------------------------------------------------------------- scan timing

TEST(ScanTiming, DefaultsAreValidAndRoundTrip) {
  sequencer::ScanTiming t;
  EXPECT_TRUE(sequencer::validate(t).ok());
  t.patternCount = 40;
  t.exposureUs = 6000;
  t.texture.placement = sequencer::TexturePlacement::Before;
  t.texture.projector = sequencer::TextureProjector::Dark;
  const auto file = std::filesystem::temp_directory_path() / "facebooth_firmware_test_timing.json";
  ASSERT_TRUE(sequencer::saveScanTiming(file, t).ok());
  auto back = sequencer::loadScanTiming(file);
  std::filesystem::remove(file);
  ASSERT_TRUE(back.ok()) << back.error().what();
  EXPECT_EQ(sequencer::toJson(*back), sequencer::toJson(t));
  EXPECT_EQ(back->patternCount, 40);
  EXPECT_EQ(back->exposureUs, 6000);
  EXPECT_EQ(back->texture.placement, sequencer::TexturePlacement::Before);
}

TEST(ScanTiming, PartialFileKeepsDefaultsAndBadValuesAreNamed) {
  auto t = sequencer::parseScanTiming(R"({"format": "facebooth-scan-timing/1", "pattern_count": 12})", "t.json");
  ASSERT_TRUE(t.ok()) << t.error().what();
  EXPECT_EQ(t->patternCount, 12);
  EXPECT_EQ(t->settleUs, sequencer::ScanTiming{}.settleUs);

  auto pulse = sequencer::parseScanTiming(
      R"({"format": "facebooth-scan-timing/1", "advance_pulse_us": 3000, "settle_us": 2000})", "t.json");
  ASSERT_FALSE(pulse.ok());
  EXPECT_TRUE(contains(pulse.error().message, "t.json: scan timing: advance_pulse_us (3000) must be shorter than settle_us"))
      << pulse.error().message;
  auto unknown = sequencer::parseScanTiming(R"({"format": "facebooth-scan-timing/1", "exposure": 5})", "t.json");
  EXPECT_TRUE(contains(unknown.error().message, "exposure: unknown key"));
  auto placement = sequencer::parseScanTiming(
      R"({"format": "facebooth-scan-timing/1", "texture": {"placement": "during"}})", "t.json");
  EXPECT_TRUE(contains(placement.error().message, "texture.placement: expected \"after\""));
  auto zero = sequencer::parseScanTiming(R"({"format": "facebooth-scan-timing/1", "exposure_us": 0})", "t.json");
  EXPECT_TRUE(contains(zero.error().message, "exposure_us: expected an integer in [1, 10000000], got 0"));
}

// ---------------------------------------------------------------- schedule()

sequencer::ScanTiming smallTiming() {
  sequencer::ScanTiming t;
  t.patternCount = 5;
  t.warmupUs = 1000;
  t.advancePulseUs = 100;
  t.settleUs = 500;
  t.triggerPulseUs = 50;
  t.exposureUs = 2000;
  t.readoutUs = 700;
  t.texture.ledSettleUs = 300;
  t.texture.exposureUs = 1500;
  return t;
}

// Structural invariants every schedule must have.
void expectWellFormed(const sequencer::Schedule& s) {
  for (std::size_t i = 0; i < s.edges.size(); ++i) {
    if (i > 0) {
      EXPECT_LE(s.edges[i - 1].nominalUs, s.edges[i].nominalUs) << "edge " << i;
    }
    for (const auto& a : s.edges[i].after) {
      EXPECT_LT(a.edge, i);
      EXPECT_GE(s.edges[i].nominalUs, s.edges[a.edge].nominalUs + a.gapUs) << "edge " << i;
    }
  }
  for (const auto& f : s.frames) {
    const auto& trig = s.edges[f.triggerEdge];
    EXPECT_EQ(trig.kind, sequencer::EdgeKind::TriggerRise);
    EXPECT_EQ(trig.frame, f.index);
    EXPECT_LE(f.stable.beginUs, f.exposure.beginUs) << "frame " << f.index;
    EXPECT_LE(f.exposure.endUs, f.stable.endUs) << "frame " << f.index;
    EXPECT_EQ(f.exposure.endUs - f.exposure.beginUs, f.exposureUs);
    EXPECT_LE(f.exposure.endUs, s.durationUs);
  }
  // Every line ends low.
  std::map<board::Role, int> last;
  for (const auto& e : s.edges) last[e.role] = e.value;
  for (const auto& [role, v] : last) EXPECT_EQ(v, 0) << board::roleName(role);
}

TEST(Schedule, PatternsThenTextureAtNominalTimes) {
  const auto t = smallTiming();
  auto s = sequencer::schedule(t);
  ASSERT_TRUE(s.ok()) << s.error().what();
  expectWellFormed(*s);
  // on + 5 × (adv↑ adv↓ trig↑ trig↓) + texture (off, LED↑, trig↑, trig↓, LED↓).
  EXPECT_EQ(s->edges.size(), 1u + 5 * 4 + 5);
  ASSERT_EQ(s->frames.size(), 6u);
  const std::int64_t period = t.settleUs + t.exposureUs + t.readoutUs;
  for (int k = 0; k < 5; ++k) {
    const auto& f = s->frames[static_cast<std::size_t>(k)];
    EXPECT_EQ(f.kind, sequencer::FrameKind::Pattern);
    EXPECT_EQ(f.pattern, k);
    EXPECT_EQ(f.index, k);
    const std::int64_t adv = t.warmupUs + k * period;
    EXPECT_EQ(f.stable.beginUs, adv + t.settleUs);
    EXPECT_EQ(f.exposure.beginUs, adv + t.settleUs);
    EXPECT_EQ(f.stable.endUs, adv + period);
  }
  const auto& tex = s->frames[5];
  EXPECT_EQ(tex.kind, sequencer::FrameKind::Texture);
  EXPECT_EQ(tex.pattern, -1);
  const std::int64_t texStart = t.warmupUs + 5 * period;
  EXPECT_EQ(tex.exposure.beginUs, texStart + t.texture.ledSettleUs);
  EXPECT_EQ(tex.stable.endUs, tex.exposure.endUs);  // LED off right at the end of the exposure
  EXPECT_EQ(s->durationUs, tex.exposure.endUs + t.readoutUs);
  // The LED is on exactly during the texture frame.
  int ledOn = 0;
  for (const auto& e : s->edges) {
    if (e.role == board::Role::IlluminationLed && e.value == 1) {
      ++ledOn;
      EXPECT_EQ(e.nominalUs, texStart);
      EXPECT_EQ(e.frame, 5);
    }
  }
  EXPECT_EQ(ledOn, 1);
  const nlohmann::json j = sequencer::scheduleJson(*s);
  EXPECT_EQ(j["edges"].size(), s->edges.size());
  EXPECT_EQ(j["frames"][5]["kind"], "texture");
}

TEST(Schedule, EveryPlacementIsWellFormed) {
  using P = sequencer::TexturePlacement;
  using J = sequencer::TextureProjector;
  for (P p : {P::After, P::Before, P::None}) {
    for (J j : {J::Off, J::Dark}) {
      auto t = smallTiming();
      t.texture.placement = p;
      t.texture.projector = j;
      auto s = sequencer::schedule(t);
      ASSERT_TRUE(s.ok());
      SCOPED_TRACE(std::string(sequencer::placementName(p)) + "/" + std::string(sequencer::projectorName(j)));
      expectWellFormed(*s);
      EXPECT_EQ(s->frames.size(), p == P::None ? 5u : 6u);
      if (p == P::Before) {
        EXPECT_EQ(s->frames.front().kind, sequencer::FrameKind::Texture);
        EXPECT_EQ(s->edges.front().kind, sequencer::EdgeKind::LedOn);
        // The first pattern trigger waits for the camera's texture readout.
        EXPECT_GE(s->frames[1].exposure.beginUs, s->frames[0].exposure.endUs + t.readoutUs);
      }
      int advances = 0;
      for (const auto& e : s->edges) advances += e.kind == sequencer::EdgeKind::AdvanceRise;
      EXPECT_EQ(advances, (p == P::After && j == J::Dark) ? 6 : 5);
    }
  }
}

TEST(Schedule, InvalidTimingIsRejected) {
  auto t = smallTiming();
  t.patternCount = 0;
  auto s = sequencer::schedule(t);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, Errc::InvalidArgument);
  EXPECT_TRUE(contains(s.error().message, "pattern_count"));
  t = smallTiming();
  t.triggerPulseUs = t.exposureUs + 1;
  EXPECT_FALSE(sequencer::schedule(t).ok());
}

TEST(Sequencer, RejectsAScheduleWithAForwardDependency) {
  gpio::MockBackend backend;
  backend.addChip("facebooth-mock", 8);
  auto b = board::loadBoard(kBoards + "mock.json");
  ASSERT_TRUE(b.ok());
  auto s = sequencer::schedule(smallTiming());
  ASSERT_TRUE(s.ok());
  s->edges[1].after.push_back({5, 0});
  sequencer::Sequencer seq(backend, *b);
  auto r = seq.run(*s);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, Errc::InvalidArgument);
  EXPECT_TRUE(backend.chip("facebooth-mock")->edges().empty());
}

// ---------------------------------------------------------------- jitter and report

TEST(Jitter, StatisticsOfKnownLateness) {
  std::vector<sequencer::EdgeRecord> edges(100);
  for (int i = 0; i < 100; ++i) edges[static_cast<std::size_t>(i)].latenessNs = (i + 1) * 1000;  // 1..100 µs
  const auto j = sequencer::jitter(edges);
  EXPECT_EQ(j.count, 100u);
  EXPECT_DOUBLE_EQ(j.meanUs, 50.5);
  EXPECT_DOUBLE_EQ(j.medianUs, 50.0);
  EXPECT_DOUBLE_EQ(j.p99Us, 99.0);
  EXPECT_DOUBLE_EQ(j.maxUs, 100.0);
  EXPECT_EQ(sequencer::jitter({}).count, 0u);
}

TEST(Report, JsonHasTheFieldsTheCliShows) {
  sequencer::ScanReport r;
  r.board = "mock";
  r.backend = "mock";
  r.completed = true;
  r.startNs = 1000;
  r.endNs = 5'001'000;
  r.frames.push_back({0, sequencer::FrameKind::Pattern, 0, 2000, 3000, 1500, 4000});
  r.edges.push_back({});
  const auto j = sequencer::reportJson(r, false);
  EXPECT_EQ(j["duration_us"], 5000);
  EXPECT_EQ(j["frames"][0]["trigger_ns"], 2000);
  EXPECT_FALSE(j.contains("edges"));
  EXPECT_TRUE(sequencer::reportJson(r, true).contains("edges"));
  EXPECT_TRUE(contains(sequencer::formatReport(r), "\"lateness_us\""));
}

}  // namespace
}  // namespace facebooth
