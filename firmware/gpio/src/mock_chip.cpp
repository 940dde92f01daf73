#include "facebooth/gpio/mock_chip.hpp"

#include <thread>

namespace facebooth::gpio {

MockChip::MockChip(std::string name, unsigned lineCount)
    : name_(std::move(name)), lineCount_(lineCount), lines_(lineCount) {}

std::optional<int> MockChip::level(unsigned offset) const {
  std::lock_guard lock(mutex_);
  if (offset >= lineCount_) return std::nullopt;
  return lines_[offset].level;
}

std::optional<std::string> MockChip::holder(unsigned offset) const {
  std::lock_guard lock(mutex_);
  if (offset >= lineCount_) return std::nullopt;
  const Line& l = lines_[offset];
  return l.foreignHolder.empty() ? l.holder : l.foreignHolder;
}

std::vector<Edge> MockChip::edges() const {
  std::lock_guard lock(mutex_);
  return edges_;
}

void MockChip::clearEdges() {
  std::lock_guard lock(mutex_);
  edges_.clear();
}

int MockChip::addObserver(EdgeObserver observer) {
  std::lock_guard lock(mutex_);
  const int id = nextObserver_++;
  observers_.emplace(id, std::move(observer));
  return id;
}

void MockChip::removeObserver(int id) {
  std::lock_guard lock(mutex_);
  observers_.erase(id);
}

void MockChip::setBusy(unsigned offset, std::string consumer) {
  std::lock_guard lock(mutex_);
  if (offset < lineCount_) lines_[offset].foreignHolder = consumer.empty() ? "unknown" : std::move(consumer);
}

void MockChip::releaseBusy(unsigned offset) {
  std::lock_guard lock(mutex_);
  if (offset < lineCount_) lines_[offset].foreignHolder.clear();
}

void MockChip::failOnEdge(unsigned offset, int k) {
  std::lock_guard lock(mutex_);
  if (offset < lineCount_ && k >= 1) lines_[offset].failAt = lines_[offset].edgeCount + k;
}

void MockChip::delayOnEdge(unsigned offset, int k, std::chrono::nanoseconds delay) {
  std::lock_guard lock(mutex_);
  if (offset < lineCount_ && k >= 1) {
    lines_[offset].delayAt = lines_[offset].edgeCount + k;
    lines_[offset].delay = delay;
  }
}

void MockChip::clearFaults() {
  std::lock_guard lock(mutex_);
  for (Line& l : lines_) {
    l.foreignHolder.clear();
    l.failAt.reset();
    l.delayAt.reset();
  }
}

Status MockChip::claim(std::span<const LineSpec> specs, std::span<const int> levels) {
  std::vector<Edge> made;
  {
    std::lock_guard lock(mutex_);
    for (const LineSpec& s : specs) {
      if (s.offset >= lineCount_) {
        return makeError(Errc::InvalidArgument, describe(s) + " does not exist: the chip has " +
                                                    std::to_string(lineCount_) + " lines");
      }
      const Line& l = lines_[s.offset];
      const std::string& by = l.foreignHolder.empty() ? l.holder : l.foreignHolder;
      if (!by.empty()) return makeError(Errc::Busy, describe(s) + " is in use by " + by);
    }
    for (const LineSpec& s : specs) lines_[s.offset].holder = s.consumer.empty() ? "?" : s.consumer;
    applyLocked(specs, levels, made);
  }
  notify(made);
  return {};
}

void MockChip::unclaim(std::span<const LineSpec> specs) {
  std::lock_guard lock(mutex_);
  for (const LineSpec& s : specs) {
    if (s.offset < lineCount_) lines_[s.offset].holder.clear();
  }
}

Result<std::int64_t> MockChip::write(std::span<const LineSpec> specs, std::span<const int> levels) {
  std::chrono::nanoseconds delay{0};
  {
    std::lock_guard lock(mutex_);
    const LineSpec* failed = nullptr;
    for (std::size_t i = 0; i < specs.size(); ++i) {
      Line& l = lines_[specs[i].offset];
      if (l.level == (levels[i] ? 1 : 0)) continue;
      ++l.edgeCount;
      if (l.failAt && *l.failAt == l.edgeCount) {
        l.failAt.reset();
        if (!failed) failed = &specs[i];
      }
      if (l.delayAt && *l.delayAt == l.edgeCount) {
        l.delayAt.reset();
        delay += l.delay;
      }
    }
    if (failed) {
      return makeError(Errc::Io, "write to " + describe(*failed) + " failed (injected mock fault)");
    }
  }
  if (delay.count() > 0) std::this_thread::sleep_for(delay);
  std::vector<Edge> made;
  std::int64_t t = 0;
  {
    std::lock_guard lock(mutex_);
    t = applyLocked(specs, levels, made);
  }
  notify(made);
  return t;
}

std::int64_t MockChip::applyLocked(std::span<const LineSpec> specs, std::span<const int> levels,
                                   std::vector<Edge>& out) {
  const std::uint64_t writeId = nextWrite_++;
  const std::size_t first = out.size();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    Line& l = lines_[specs[i].offset];
    const int level = levels[i] ? 1 : 0;
    if (l.level == level) continue;
    l.level = level;
    Edge e;
    e.chip = name_;
    e.offset = specs[i].offset;
    e.consumer = specs[i].consumer;
    e.level = level;
    e.value = specs[i].activeLow ? 1 - level : level;
    e.write = writeId;
    out.push_back(std::move(e));
  }
  // The timestamp is taken after every level of the write is applied: "right after the write".
  const std::int64_t t = monotonicNs();
  for (std::size_t i = first; i < out.size(); ++i) {
    out[i].tNs = t;
    edges_.push_back(out[i]);
  }
  return t;
}

void MockChip::notify(const std::vector<Edge>& edges) {
  if (edges.empty()) return;
  std::vector<EdgeObserver> observers;
  {
    std::lock_guard lock(mutex_);
    observers.reserve(observers_.size());
    for (const auto& [id, fn] : observers_) observers.push_back(fn);
  }
  for (const Edge& e : edges) {
    for (const EdgeObserver& fn : observers) fn(e);
  }
}

namespace {

// Levels the chip stores are electrical; the group converts from/to logical values.
class MockLineGroup final : public LineGroup {
 public:
  MockLineGroup(std::shared_ptr<MockChip> chip, std::vector<LineSpec> lines)
      : chip_(std::move(chip)), lines_(std::move(lines)) {}
  ~MockLineGroup() override { release(); }

  std::span<const LineSpec> lines() const override { return lines_; }

  Result<std::int64_t> set(std::span<const int> values) override {
    if (!chip_) return makeError(Errc::InvalidArgument, "set() on released lines of a mock chip");
    if (values.size() != lines_.size()) {
      return makeError(Errc::InvalidArgument, "set() with " + std::to_string(values.size()) +
                                                  " values for " + std::to_string(lines_.size()) +
                                                  " lines on " + chip_->name());
    }
    levels_.resize(values.size());
    for (std::size_t i = 0; i < values.size(); ++i) {
      levels_[i] = (values[i] != 0) != lines_[i].activeLow ? 1 : 0;
    }
    return chip_->write(lines_, levels_);
  }

  Result<std::vector<int>> get() override {
    if (!chip_) return makeError(Errc::InvalidArgument, "get() on released lines of a mock chip");
    std::vector<int> values;
    values.reserve(lines_.size());
    for (const LineSpec& l : lines_) {
      const int level = chip_->level(l.offset).value_or(0);
      values.push_back(l.activeLow ? 1 - level : level);
    }
    return values;
  }

  void release() override {
    if (!chip_) return;
    chip_->unclaim(lines_);
    chip_.reset();
  }
  bool released() const override { return !chip_; }

 private:
  std::shared_ptr<MockChip> chip_;
  std::vector<LineSpec> lines_;
  std::vector<int> levels_;  // scratch, so that set() does not allocate in the timing loop
};

}  // namespace

std::shared_ptr<MockChip> MockBackend::addChip(const std::string& name, unsigned lineCount) {
  std::lock_guard lock(mutex_);
  auto& slot = chips_[name];
  if (!slot) slot = std::make_shared<MockChip>(name, lineCount);
  return slot;
}

void MockBackend::removeChip(const std::string& name) {
  std::lock_guard lock(mutex_);
  chips_.erase(name);
}

std::shared_ptr<MockChip> MockBackend::chip(const std::string& name) const {
  std::lock_guard lock(mutex_);
  auto it = chips_.find(name);
  return it == chips_.end() ? nullptr : it->second;
}

Result<std::unique_ptr<LineGroup>> MockBackend::requestOutputs(std::span<const LineSpec> lines,
                                                               std::span<const int> initial) {
  if (Status s = validateRequest(lines, initial); !s) return s.error();
  std::shared_ptr<MockChip> c = chip(lines.front().chip);
  if (!c) {
    std::string known;
    {
      std::lock_guard lock(mutex_);
      for (const auto& [n, _] : chips_) known += (known.empty() ? "" : ", ") + n;
    }
    return makeError(Errc::NotFound, "GPIO chip '" + lines.front().chip +
                                         "' not found (mock chips: " +
                                         (known.empty() ? std::string("none") : known) + ")");
  }
  std::vector<int> levels;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    levels.push_back((initial[i] != 0) != lines[i].activeLow ? 1 : 0);
  }
  if (Status s = c->claim(lines, levels); !s) return s.error();
  return std::unique_ptr<LineGroup>(
      new MockLineGroup(std::move(c), std::vector<LineSpec>(lines.begin(), lines.end())));
}

}  // namespace facebooth::gpio
