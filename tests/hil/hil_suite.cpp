// Hardware-in-the-loop suite: full scan sequences on a Rig (MockChip or a real gpiochip), with
// assertions on the recorded waveform. Shared by hil_mock_test and hil_gpiod_test.
//
// Timing assertions are one-sided where the design guarantees it (a pulse is never shorter
// than nominal, an exposure never leaves the stable window: the sequencer enforces both on
// measured times) and generous on the other side (kSlackNs), so load cannot make them flaky.
#include "hil_rig.hpp"

#include "facebooth/sequencer/report_json.hpp"
#include "facebooth/sequencer/sequencer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

namespace facebooth::hil {

std::vector<RigParam> hilRigs();  // one per executable

namespace {

using namespace std::chrono_literals;
using sequencer::FrameKind;
using sequencer::ScanTiming;

constexpr std::int64_t kSlackNs = 200'000'000;     // 200 ms: an upper bound no loaded CI reaches
constexpr std::int64_t kToleranceUs = 250'000;     // board tolerance for the HIL runs

ScanTiming fastTiming(int patterns = 40) {
  ScanTiming t;
  t.patternCount = patterns;
  t.warmupUs = 1000;
  t.advancePulseUs = 100;
  t.settleUs = 500;
  t.triggerPulseUs = 100;
  t.exposureUs = 1000;
  t.readoutUs = 500;
  t.texture.ledSettleUs = 300;
  t.texture.exposureUs = 800;
  return t;
}

struct Waveform {
  // Edges of one line (by offset), in time order.
  std::map<unsigned, std::vector<gpio::Edge>> byLine;
  std::vector<gpio::Edge> all;

  explicit Waveform(std::vector<gpio::Edge> edges) : all(std::move(edges)) {
    for (const gpio::Edge& e : all) byLine[e.offset].push_back(e);
  }
  std::vector<gpio::Edge> rises(unsigned offset) const { return filter(offset, 1); }
  std::vector<gpio::Edge> falls(unsigned offset) const { return filter(offset, 0); }
  std::vector<gpio::Edge> filter(unsigned offset, int value) const {
    std::vector<gpio::Edge> out;
    auto it = byLine.find(offset);
    if (it == byLine.end()) return out;
    for (const gpio::Edge& e : it->second) {
      if (e.value == value) out.push_back(e);
    }
    return out;
  }
  // Logical value of a line after every edge up to and including time t.
  int valueAt(unsigned offset, std::int64_t t) const {
    int v = 0;
    auto it = byLine.find(offset);
    if (it == byLine.end()) return v;
    for (const gpio::Edge& e : it->second) {
      if (e.tNs <= t) v = e.value;
    }
    return v;
  }
};

class HilTest : public ::testing::TestWithParam<RigParam> {
 protected:
  void SetUp() override {
    rig_ = GetParam().make();
    board_ = rig_->board();
    board_.tolerances.maxLatenessUs = kToleranceUs;
    rig_->clearEdges();
  }

  Result<sequencer::ScanReport> scan(const ScanTiming& timing, const sequencer::RunControl& control = {}) {
    auto s = sequencer::schedule(timing);
    EXPECT_TRUE(s.ok());
    schedule_ = *s;
    seq_ = std::make_unique<sequencer::Sequencer>(rig_->backend(), board_);
    return seq_->run(schedule_, control);
  }

  // Every line ends at its safe (logical 0) value, in the record and, when observable, on the chip.
  void expectSafeState(const char* when) {
    const Waveform w(rig_->edges());
    for (const gpio::LineSpec& l : board_.allLines()) {
      auto it = w.byLine.find(l.offset);
      if (it != w.byLine.end()) {
        EXPECT_EQ(it->second.back().value, 0) << when << ": " << gpio::describe(l) << " left asserted";
      }
      if (auto level = rig_->level(l.offset)) {
        EXPECT_EQ(*level, l.activeLow ? 1 : 0) << when << ": " << gpio::describe(l) << " level";
      }
    }
  }

  // The lines are released: the whole board can be requested again.
  void expectReleased() {
    const auto all = board_.allLines();
    const std::vector<int> zeros(all.size(), 0);
    auto g = rig_->backend().requestOutputs(all, zeros);
    ASSERT_TRUE(g.ok()) << g.error().what();
    (*g)->release();
  }

  std::vector<unsigned> triggerOffsets() const {
    std::vector<unsigned> o;
    for (const auto& t : board_.cameraTriggers) o.push_back(t.offset);
    return o;
  }

  std::unique_ptr<Rig> rig_;
  board::BoardConfig board_;
  sequencer::Schedule schedule_;
  std::unique_ptr<sequencer::Sequencer> seq_;
};

TEST_P(HilTest, FullScanWaveformMatchesTheTiming) {
  const ScanTiming t = fastTiming(40);
  auto report = scan(t);
  ASSERT_TRUE(report.ok()) << report.error().what();
  const Waveform w(rig_->edges());
  const unsigned enable = board_.projectorEnable.offset;
  const unsigned advance = board_.projectorAdvance.offset;
  const unsigned led = board_.illuminationLed.offset;
  const auto triggers = triggerOffsets();

  // Counts: 40 advances, 41 triggers per camera (40 patterns + texture), one LED pulse,
  // one projector on/off.
  ASSERT_EQ(w.rises(advance).size(), 40u);
  ASSERT_EQ(w.falls(advance).size(), 40u);
  for (unsigned o : triggers) {
    ASSERT_EQ(w.rises(o).size(), 41u) << "trigger line " << o;
    ASSERT_EQ(w.falls(o).size(), 41u) << "trigger line " << o;
  }
  ASSERT_EQ(w.rises(led).size(), 1u);
  ASSERT_EQ(w.falls(led).size(), 1u);
  ASSERT_EQ(w.rises(enable).size(), 1u);
  ASSERT_EQ(w.falls(enable).size(), 1u);
  EXPECT_EQ(report->edges.size(), schedule_.edges.size());
  EXPECT_EQ(report->lateness.count, schedule_.edges.size());
  ASSERT_EQ(report->frames.size(), 41u);

  // One shared trigger edge for all cameras: same write, same timestamp.
  for (std::size_t k = 0; k < 41; ++k) {
    const gpio::Edge first = w.rises(triggers[0])[k];
    for (unsigned o : triggers) {
      EXPECT_EQ(w.rises(o)[k].write, first.write) << "frame " << k;
      EXPECT_EQ(w.rises(o)[k].tNs, first.tNs) << "frame " << k;
      EXPECT_EQ(w.falls(o)[k].write, w.falls(triggers[0])[k].write) << "frame " << k;
    }
    // The report's trigger timestamp is the recorded edge (the capture layer matches with it).
    EXPECT_EQ(report->frames[k].triggerNs, first.tNs) << "frame " << k;
  }

  const auto adv = w.rises(advance);
  const auto advFall = w.falls(advance);
  const auto trig = w.rises(triggers[0]);
  const auto trigFall = w.falls(triggers[0]);
  const std::int64_t period = sequencer::patternPeriodUs(t) * 1000;
  EXPECT_GE(adv[0].tNs - w.rises(enable)[0].tNs, t.warmupUs * 1000);
  for (std::size_t k = 0; k < 40; ++k) {
    // Order: advance k -> trigger k -> advance k+1.
    EXPECT_LT(adv[k].tNs, trig[k].tNs);
    if (k + 1 < 40) {
      EXPECT_LT(trig[k].tNs, adv[k + 1].tNs);
    }
    // Pulse widths and spacing: never below nominal, never absurdly above.
    const std::int64_t advWidth = advFall[k].tNs - adv[k].tNs;
    EXPECT_GE(advWidth, t.advancePulseUs * 1000) << "advance pulse " << k;
    EXPECT_LE(advWidth, t.advancePulseUs * 1000 + kSlackNs) << "advance pulse " << k;
    const std::int64_t trigWidth = trigFall[k].tNs - trig[k].tNs;
    EXPECT_GE(trigWidth, t.triggerPulseUs * 1000) << "trigger pulse " << k;
    EXPECT_LE(trigWidth, t.triggerPulseUs * 1000 + kSlackNs) << "trigger pulse " << k;
    EXPECT_GE(trig[k].tNs - adv[k].tNs, t.settleUs * 1000) << "settle " << k;
    if (k + 1 < 40) {
      EXPECT_GE(adv[k + 1].tNs - adv[k].tNs, period) << "spacing " << k;
      EXPECT_LE(adv[k + 1].tNs - adv[k].tNs, period + kSlackNs) << "spacing " << k;
    }
    // The exposure window lies inside the projector's stable window (measured).
    const auto& f = report->frames[k];
    EXPECT_EQ(f.kind, FrameKind::Pattern);
    EXPECT_EQ(f.pattern, static_cast<int>(k));
    EXPECT_EQ(f.stableBeginNs, adv[k].tNs + t.settleUs * 1000);
    EXPECT_LE(f.stableBeginNs, f.triggerNs) << "frame " << k;
    EXPECT_LE(f.exposureEndNs, f.stableEndNs) << "frame " << k;
    EXPECT_EQ(f.stableEndNs, k + 1 < 40 ? adv[k + 1].tNs : w.falls(enable)[0].tNs);
    // Projector on, LED off during every pattern exposure.
    EXPECT_EQ(w.valueAt(enable, f.triggerNs), 1);
    EXPECT_EQ(w.valueAt(led, f.triggerNs), 0);
    EXPECT_EQ(w.valueAt(led, f.exposureEndNs), 0);
  }

  // The LED is on only during the texture frame, with the projector off, around its exposure.
  const auto& tex = report->frames[40];
  EXPECT_EQ(tex.kind, FrameKind::Texture);
  const std::int64_t ledOn = w.rises(led)[0].tNs;
  const std::int64_t ledOff = w.falls(led)[0].tNs;
  EXPECT_GE(ledOn, report->frames[39].exposureEndNs);
  EXPECT_GE(tex.triggerNs - ledOn, t.texture.ledSettleUs * 1000);
  EXPECT_GE(ledOff, tex.exposureEndNs);
  EXPECT_LE(w.falls(enable)[0].tNs, tex.triggerNs);
  EXPECT_LE(tex.stableBeginNs, tex.triggerNs);
  EXPECT_LE(tex.exposureEndNs, tex.stableEndNs);
  for (std::size_t k = 0; k < 40; ++k) {
    EXPECT_FALSE(trig[k].tNs >= ledOn && trig[k].tNs < ledOff) << "pattern trigger " << k << " under LED";
  }

  // Lateness statistics are consistent and nothing was beyond tolerance.
  EXPECT_LE(report->lateness.medianUs, report->lateness.p99Us);
  EXPECT_LE(report->lateness.p99Us, report->lateness.maxUs);
  EXPECT_LE(report->lateness.maxUs, static_cast<double>(kToleranceUs));
  EXPECT_GE(report->lateness.medianUs, 0.0);
  EXPECT_TRUE(report->completed);
  expectSafeState("after a complete scan");
  expectReleased();

  const nlohmann::json j = sequencer::reportJson(*report, true);
  EXPECT_EQ(j["frames"].size(), 41u);
  EXPECT_EQ(j["edges"].size(), schedule_.edges.size());
  EXPECT_TRUE(j["completed"].get<bool>());
}

TEST_P(HilTest, TextureBeforeAndDarkProjectorKeepTheLedToTheTextureFrame) {
  for (auto [placement, projector] :
       {std::pair{sequencer::TexturePlacement::Before, sequencer::TextureProjector::Off},
        std::pair{sequencer::TexturePlacement::After, sequencer::TextureProjector::Dark}}) {
    rig_->clearEdges();
    ScanTiming t = fastTiming(8);
    t.texture.placement = placement;
    t.texture.projector = projector;
    auto report = scan(t);
    ASSERT_TRUE(report.ok()) << report.error().what();
    const Waveform w(rig_->edges());
    const unsigned led = board_.illuminationLed.offset;
    const unsigned enable = board_.projectorEnable.offset;
    ASSERT_EQ(w.rises(led).size(), 1u);
    const std::int64_t ledOn = w.rises(led)[0].tNs;
    const std::int64_t ledOff = w.falls(led)[0].tNs;
    ASSERT_EQ(report->frames.size(), 9u);
    for (const auto& f : report->frames) {
      EXPECT_LE(f.stableBeginNs, f.triggerNs) << "frame " << f.index;
      EXPECT_LE(f.exposureEndNs, f.stableEndNs) << "frame " << f.index;
      const bool under = f.triggerNs >= ledOn && f.triggerNs < ledOff;
      EXPECT_EQ(under, f.kind == FrameKind::Texture) << "frame " << f.index;
    }
    const auto& tex = placement == sequencer::TexturePlacement::Before ? report->frames.front()
                                                                       : report->frames.back();
    EXPECT_EQ(tex.kind, FrameKind::Texture);
    if (projector == sequencer::TextureProjector::Off) {
      EXPECT_EQ(w.valueAt(enable, tex.triggerNs), 0);
    } else {
      // Dark: a 9th advance to the black pattern, settled before the texture trigger.
      const auto adv = w.rises(board_.projectorAdvance.offset);
      ASSERT_EQ(adv.size(), 9u);
      EXPECT_GE(tex.triggerNs - adv.back().tNs, t.settleUs * 1000);
      EXPECT_EQ(w.valueAt(enable, tex.triggerNs), 1);
    }
    expectSafeState("after a texture variant");
  }
}

TEST_P(HilTest, WriteFailureOnFrame17DrivesTheSafeState) {
  const auto triggers = triggerOffsets();
  // Frame k's trigger rise is the (2k+1)-th edge of a trigger line.
  rig_->failOnEdge(triggers[0], 2 * 17 + 1);
  auto report = scan(fastTiming(40));
  ASSERT_FALSE(report.ok());
  EXPECT_EQ(report.error().code, Errc::Io);
  EXPECT_NE(report.error().message.find("frame 17 (pattern 17)"), std::string::npos) << report.error().message;
  EXPECT_NE(report.error().message.find("camera_trigger trigger rise"), std::string::npos) << report.error().message;
  EXPECT_NE(report.error().message.find("safe state driven"), std::string::npos);
  const Waveform w(rig_->edges());
  for (unsigned o : triggers) EXPECT_EQ(w.rises(o).size(), 17u);
  EXPECT_EQ(w.rises(board_.projectorAdvance.offset).size(), 18u);
  EXPECT_TRUE(w.rises(board_.illuminationLed.offset).empty());
  EXPECT_FALSE(seq_->lastReport().completed);
  EXPECT_EQ(seq_->lastReport().frames[16].triggerNs, w.rises(triggers[0])[16].tNs);
  EXPECT_EQ(seq_->lastReport().frames[17].triggerNs, 0);
  expectSafeState("after a write failure");
  expectReleased();
}

TEST_P(HilTest, DeadlineMissFromAnInjectedDelayDrivesTheSafeState) {
  // The 11th advance rise (frame 10) stalls for twice the tolerance.
  rig_->delayOnEdge(board_.projectorAdvance.offset, 2 * 10 + 1, std::chrono::microseconds(2 * kToleranceUs));
  auto report = scan(fastTiming(40));
  ASSERT_FALSE(report.ok());
  EXPECT_EQ(report.error().code, Errc::DeadlineMissed);
  EXPECT_NE(report.error().message.find("frame 10 (pattern 10)"), std::string::npos) << report.error().message;
  EXPECT_NE(report.error().message.find("projector_advance advance rise"), std::string::npos) << report.error().message;
  const Waveform w(rig_->edges());
  EXPECT_EQ(w.rises(board_.projectorAdvance.offset).size(), 11u);
  for (unsigned o : triggerOffsets()) EXPECT_EQ(w.rises(o).size(), 10u);  // frame 10 never exposed
  EXPECT_GE(seq_->lastReport().lateness.maxUs, static_cast<double>(kToleranceUs));
  expectSafeState("after a deadline miss");
  expectReleased();
}

TEST_P(HilTest, AbortFromAnotherThreadStopsBeforeTheNextEdge) {
  std::atomic<bool> abort{false};
  std::mutex m;
  std::condition_variable cv;
  bool reached = false;
  sequencer::RunControl control;
  control.abort = &abort;
  // At frame 5's trigger, hold the sequencing thread until the other thread has aborted, so
  // the outcome does not depend on scheduling.
  control.onEdge = [&](const sequencer::EdgeRecord& e) {
    if (e.kind != sequencer::EdgeKind::TriggerRise || e.frame != 5) return;
    std::unique_lock lock(m);
    reached = true;
    cv.notify_all();
    cv.wait(lock, [&] { return abort.load(); });
  };
  std::thread operatorThread([&] {
    std::unique_lock lock(m);
    cv.wait(lock, [&] { return reached; });
    abort.store(true);
    cv.notify_all();
  });
  auto report = scan(fastTiming(40), control);
  operatorThread.join();
  ASSERT_FALSE(report.ok());
  EXPECT_EQ(report.error().code, Errc::Aborted);
  EXPECT_NE(report.error().message.find("frame 5"), std::string::npos) << report.error().message;
  const Waveform w(rig_->edges());
  for (unsigned o : triggerOffsets()) EXPECT_EQ(w.rises(o).size(), 6u);
  expectSafeState("after an abort");
  expectReleased();
}

TEST_P(HilTest, BusyLineIsReportedWithItsHolderAndNothingIsLeftHeld) {
  const gpio::LineSpec centre = board_.cameraTriggers[1];
  ASSERT_TRUE(rig_->occupy(centre.offset, "hil-blocker").ok());
  auto report = scan(fastTiming(4));
  ASSERT_FALSE(report.ok());
  EXPECT_EQ(report.error().code, Errc::Busy);
  EXPECT_NE(report.error().message.find(gpio::describe(centre) + " is in use by hil-blocker"),
            std::string::npos)
      << report.error().message;
  const Waveform w(rig_->edges());
  for (const auto& [offset, edges] : w.byLine) {
    for (const auto& e : edges) EXPECT_EQ(e.value, 0) << "line " << offset << " asserted while failing";
  }
  rig_->vacate(centre.offset);
  expectReleased();
  // And the booth works again once the line is free.
  auto again = scan(fastTiming(4));
  EXPECT_TRUE(again.ok()) << again.error().what();
}

TEST_P(HilTest, MissingChipIsNamed) {
  for (auto* l : {&board_.projectorEnable, &board_.projectorAdvance, &board_.illuminationLed}) {
    l->chip = "facebooth-no-such-chip";
  }
  for (auto& l : board_.cameraTriggers) l.chip = "facebooth-no-such-chip";
  auto report = scan(fastTiming(4));
  ASSERT_FALSE(report.ok());
  EXPECT_EQ(report.error().code, Errc::NotFound);
  EXPECT_NE(report.error().message.find("'facebooth-no-such-chip' not found"), std::string::npos)
      << report.error().message;
  EXPECT_TRUE(rig_->edges().empty());
}

TEST_P(HilTest, ExceptionFromTheEdgeCallbackStillLeavesTheSafeState) {
  sequencer::RunControl control;
  control.onEdge = [](const sequencer::EdgeRecord& e) {
    if (e.kind == sequencer::EdgeKind::TriggerRise && e.frame == 3) throw std::runtime_error("camera layer bug");
  };
  EXPECT_THROW((void)scan(fastTiming(10), control), std::runtime_error);
  // The trigger of frame 3 is still high at the throw; the guard must have brought it down.
  expectSafeState("after an exception in onEdge");
  expectReleased();
}

TEST_P(HilTest, DriveSafeStateBringsEverythingDown) {
  const auto all = board_.allLines();
  {
    auto g = rig_->backend().requestOutputs(all, std::vector<int>(all.size(), 1));
    ASSERT_TRUE(g.ok()) << g.error().what();
    (*g)->release();
  }
  ASSERT_TRUE(sequencer::driveSafeState(rig_->backend(), board_).ok());
  expectSafeState("after driveSafeState");
  expectReleased();
}

TEST_P(HilTest, BackToBackScansReuseTheLines) {
  sequencer::Sequencer seq(rig_->backend(), board_);
  auto s = sequencer::schedule(fastTiming(6));
  ASSERT_TRUE(s.ok());
  for (int i = 0; i < 3; ++i) {
    auto r = seq.run(*s);
    ASSERT_TRUE(r.ok()) << "scan " << i << ": " << r.error().what();
    EXPECT_EQ(r->frames.size(), 7u);
  }
  const Waveform w(rig_->edges());
  EXPECT_EQ(w.rises(board_.cameraTriggers[2].offset).size(), 21u);
  expectSafeState("after three scans");
}

INSTANTIATE_TEST_SUITE_P(Rig, HilTest, ::testing::ValuesIn(hilRigs()),
                         [](const ::testing::TestParamInfo<RigParam>& p) { return p.param.name; });

}  // namespace
}  // namespace facebooth::hil
