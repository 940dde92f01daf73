// The HIL suite on a real gpiochip through the libgpiod backend. Chip: $FACEBOOTH_GPIO_CHIP,
// else a live gpio-sim chip (configfs or a /dev/gpiochip* labelled "gpio-sim..."); none ->
// exit 77 (skipped). Lines: offsets 0..5, or $FACEBOOTH_GPIO_OFFSETS="e,a,t1,t2,t3,led".
// WARNING: on a real board these lines are toggled; use a free header or gpio-sim.
//
// The gpiod backend cannot inject faults or record what it wrote, so the rig wraps it in a
// recording, fault-injecting decorator with the MockChip's semantics; busy lines are real
// (a second libgpiod request holds them).
#include "hil_rig.hpp"

#include "facebooth/gpio/gpiod_backend.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

namespace facebooth::hil {
namespace {

std::string g_chip;
std::vector<unsigned> g_offsets = {0, 1, 2, 3, 4, 5};
std::string g_simValueDir;  // gpio-sim's sysfs dir with sim_gpio<N>/value, if found

std::string readFirstLine(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::string s;
  std::getline(in, s);
  return s;
}

// A live gpio-sim bank from configfs: /sys/kernel/config/gpio-sim/<dev>/live == 1,
// <dev>/<bank>/chip_name = "gpiochipN".
std::string findConfigfsSim() {
  const std::filesystem::path root = "/sys/kernel/config/gpio-sim";
  std::error_code ec;
  for (const auto& dev : std::filesystem::directory_iterator(root, ec)) {
    if (readFirstLine(dev.path() / "live") != "1") continue;
    for (const auto& bank : std::filesystem::directory_iterator(dev.path(), ec)) {
      if (!bank.is_directory()) continue;
      const std::string chip = readFirstLine(bank.path() / "chip_name");
      if (!chip.empty()) return chip;
    }
  }
  return {};
}

std::string findLabelledSim() {
  std::error_code ec;
  std::vector<std::string> chips;
  for (const auto& e : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("gpiochip", 0) == 0) chips.push_back(n);
  }
  std::sort(chips.begin(), chips.end());
  for (const std::string& c : chips) {
    auto label = gpio::chipLabel(c);
    if (label && label->rfind("gpio-sim", 0) == 0) return c;
  }
  return {};
}

// gpio-sim exposes the level it sees at /sys/devices/platform/<dev>/<gpiochipN>/sim_gpio<k>/value.
std::string findSimValueDir(const std::string& chip) {
  std::error_code ec;
  for (const auto& dev : std::filesystem::directory_iterator("/sys/devices/platform", ec)) {
    if (dev.path().filename().string().rfind("gpio-sim", 0) != 0) continue;
    const std::filesystem::path dir = dev.path() / chip;
    if (std::filesystem::exists(dir / "sim_gpio0" / "value", ec)) return dir.string();
  }
  return {};
}

// Records every edge written through it and injects MockChip-style faults.
class TapBackend final : public gpio::GpioBackend {
 public:
  struct Line {
    int level = 0;
    int edgeCount = 0;
    std::optional<int> failAt, delayAt;
    std::chrono::nanoseconds delay{0};
  };
  struct State {
    std::mutex mutex;
    std::map<unsigned, Line> lines;
    std::vector<gpio::Edge> edges;
    std::uint64_t nextWrite = 1;
  };

  std::string_view name() const override { return "gpiod"; }
  Result<std::unique_ptr<gpio::LineGroup>> requestOutputs(std::span<const gpio::LineSpec> lines,
                                                          std::span<const int> initial) override {
    auto g = inner_.requestOutputs(lines, initial);
    if (!g) return g.error();
    std::vector<int> levels;
    for (std::size_t i = 0; i < lines.size(); ++i) levels.push_back((initial[i] != 0) != lines[i].activeLow);
    record(lines, levels, gpio::monotonicNs());
    return std::unique_ptr<gpio::LineGroup>(new Group(*this, std::move(*g)));
  }

  State state;

 private:
  class Group final : public gpio::LineGroup {
   public:
    Group(TapBackend& tap, std::unique_ptr<gpio::LineGroup> inner) : tap_(tap), inner_(std::move(inner)) {}
    std::span<const gpio::LineSpec> lines() const override { return inner_->lines(); }
    Result<std::int64_t> set(std::span<const int> values) override {
      const auto specs = inner_->lines();
      if (values.size() != specs.size()) return inner_->set(values);
      std::vector<int> levels;
      for (std::size_t i = 0; i < specs.size(); ++i) levels.push_back((values[i] != 0) != specs[i].activeLow);
      std::chrono::nanoseconds delay{0};
      {
        std::lock_guard lock(tap_.state.mutex);
        bool fail = false;
        for (std::size_t i = 0; i < specs.size(); ++i) {
          Line& l = tap_.state.lines[specs[i].offset];
          if (l.level == levels[i]) continue;
          ++l.edgeCount;
          if (l.failAt && *l.failAt == l.edgeCount) { l.failAt.reset(); fail = true; }
          if (l.delayAt && *l.delayAt == l.edgeCount) { l.delayAt.reset(); delay += l.delay; }
        }
        if (fail) return makeError(Errc::Io, "write to " + gpio::describe(specs[0]) + " failed (injected HIL fault)");
      }
      if (delay.count() > 0) std::this_thread::sleep_for(delay);
      auto t = inner_->set(values);
      if (t) tap_.record(specs, levels, *t);
      return t;
    }
    Result<std::vector<int>> get() override { return inner_->get(); }
    void release() override { inner_->release(); }
    bool released() const override { return inner_->released(); }

   private:
    TapBackend& tap_;
    std::unique_ptr<gpio::LineGroup> inner_;
  };

  void record(std::span<const gpio::LineSpec> specs, const std::vector<int>& levels, std::int64_t t) {
    std::lock_guard lock(state.mutex);
    const std::uint64_t id = state.nextWrite++;
    for (std::size_t i = 0; i < specs.size(); ++i) {
      Line& l = state.lines[specs[i].offset];
      if (l.level == levels[i]) continue;
      l.level = levels[i];
      gpio::Edge e;
      e.chip = specs[i].chip;
      e.offset = specs[i].offset;
      e.consumer = specs[i].consumer;
      e.level = levels[i];
      e.value = specs[i].activeLow ? 1 - levels[i] : levels[i];
      e.tNs = t;
      e.write = id;
      state.edges.push_back(e);
    }
  }

  gpio::GpiodBackend inner_;
};

class GpiodRig final : public Rig {
 public:
  GpiodRig() {
    auto line = [&](unsigned i, const std::string& label) {
      return gpio::LineSpec{g_chip, g_offsets[i], false, label};
    };
    board_.name = "hil-gpiod";
    board_.projectorEnable = line(0, "projector_enable");
    board_.projectorAdvance = line(1, "projector_advance");
    board_.cameraTriggers = {line(2, "cam_left_trigger"), line(3, "cam_centre_trigger"),
                             line(4, "cam_right_trigger")};
    board_.illuminationLed = line(5, "illumination_led");
    // Start from the safe state so the recorded waveform begins at known levels.
    if (Status s = backendSafe(); !s) throw std::runtime_error(s.error().what());
    clearEdges();
  }
  gpio::GpioBackend& backend() override { return tap_; }
  board::BoardConfig board() const override { return board_; }
  std::vector<gpio::Edge> edges() const override {
    std::lock_guard lock(tap_.state.mutex);
    return tap_.state.edges;
  }
  void clearEdges() override {
    std::lock_guard lock(tap_.state.mutex);
    tap_.state.edges.clear();
  }
  void failOnEdge(unsigned offset, int k) override {
    std::lock_guard lock(tap_.state.mutex);
    auto& l = tap_.state.lines[offset];
    l.failAt = l.edgeCount + k;
  }
  void delayOnEdge(unsigned offset, int k, std::chrono::nanoseconds d) override {
    std::lock_guard lock(tap_.state.mutex);
    auto& l = tap_.state.lines[offset];
    l.delayAt = l.edgeCount + k;
    l.delay = d;
  }
  Status occupy(unsigned offset, const std::string& consumer) override {
    const gpio::LineSpec spec{g_chip, offset, false, consumer};
    const int zero = 0;
    auto g = blockerBackend_.requestOutputs({&spec, 1}, {&zero, 1});
    if (!g) return g.error();
    blockers_[offset] = std::move(*g);
    return {};
  }
  void vacate(unsigned offset) override { blockers_.erase(offset); }
  std::optional<int> level(unsigned offset) const override {
    if (g_simValueDir.empty()) return std::nullopt;
    const std::string v = readFirstLine(g_simValueDir + "/sim_gpio" + std::to_string(offset) + "/value");
    if (v.empty()) return std::nullopt;
    return v == "1" ? 1 : 0;
  }

 private:
  Status backendSafe() {
    const auto all = board_.allLines();
    const std::vector<int> zeros(all.size(), 0);
    auto g = tap_.requestOutputs(all, zeros);
    if (!g) return g.error();
    (*g)->release();
    return {};
  }

  mutable TapBackend tap_;  // edges() is const but locks the tap
  gpio::GpiodBackend blockerBackend_;
  std::map<unsigned, std::unique_ptr<gpio::LineGroup>> blockers_;
  board::BoardConfig board_;
};

}  // namespace

std::vector<RigParam> hilRigs() {
  return {{"gpiod", [] { return std::unique_ptr<Rig>(new GpiodRig()); }}};
}

}  // namespace facebooth::hil

int main(int argc, char** argv) {
  using namespace facebooth::hil;
  if (const char* env = std::getenv("FACEBOOTH_GPIO_CHIP"); env && *env) {
    g_chip = env;
  } else {
    g_chip = findConfigfsSim();
    if (g_chip.empty()) g_chip = findLabelledSim();
  }
  if (g_chip.empty()) {
    std::fprintf(stderr,
                 "hil_gpiod_test: skipped: no GPIO chip to test on ($FACEBOOTH_GPIO_CHIP unset, no "
                 "live gpio-sim bank in /sys/kernel/config/gpio-sim, no /dev/gpiochip* labelled "
                 "gpio-sim*); see firmware/README.md for the gpio-sim recipe\n");
    return 77;
  }
  if (const char* env = std::getenv("FACEBOOTH_GPIO_OFFSETS"); env && *env) {
    std::vector<unsigned> offsets;
    std::stringstream ss(env);
    std::string item;
    while (std::getline(ss, item, ',')) offsets.push_back(static_cast<unsigned>(std::stoul(item)));
    if (offsets.size() != 6) {
      std::fprintf(stderr, "hil_gpiod_test: FACEBOOTH_GPIO_OFFSETS needs 6 offsets (enable, advance, "
                           "3 triggers, LED), got %zu\n", offsets.size());
      return 2;
    }
    g_offsets = offsets;
  }
  auto count = facebooth::gpio::chipLineCount(g_chip);
  if (!count) {
    std::fprintf(stderr, "hil_gpiod_test: %s\n", count.error().what().c_str());
    return 1;
  }
  for (unsigned o : g_offsets) {
    if (o >= *count) {
      std::fprintf(stderr, "hil_gpiod_test: chip %s has %u lines, the rig needs offset %u\n",
                   g_chip.c_str(), *count, o);
      return 1;
    }
  }
  g_simValueDir = findSimValueDir(g_chip);
  std::fprintf(stderr, "hil_gpiod_test: running on %s (%u lines)%s\n", g_chip.c_str(), *count,
               g_simValueDir.empty() ? "" : ", reading levels back from gpio-sim sysfs");
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
