#include "facebooth/sequencer/sequencer.hpp"

#include "facebooth/core/log.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

namespace facebooth::sequencer {

struct Sequencer::Groups {
  std::unique_ptr<gpio::LineGroup> enable;
  std::unique_ptr<gpio::LineGroup> advance;
  std::unique_ptr<gpio::LineGroup> trigger;
  std::unique_ptr<gpio::LineGroup> led;
  std::vector<int> one = {1};
  std::vector<int> zero = {0};
  std::vector<int> triggerOn;   // every camera line, asserted in one write
  std::vector<int> triggerOff;

  gpio::LineGroup* group(Role role) const {
    switch (role) {
      case Role::ProjectorEnable: return enable.get();
      case Role::ProjectorAdvance: return advance.get();
      case Role::CameraTrigger: return trigger.get();
      case Role::IlluminationLed: return led.get();
    }
    return nullptr;
  }
  const std::vector<int>& values(Role role, int value) const {
    if (role == Role::CameraTrigger) return value ? triggerOn : triggerOff;
    return value ? one : zero;
  }
};

namespace {

// Requests every line of the board, each role as one group, all driven to the safe state
// (logical 0) by the request itself.
Status requestAll(gpio::GpioBackend& backend, const board::BoardConfig& board,
                  std::unique_ptr<gpio::LineGroup>* enable, std::unique_ptr<gpio::LineGroup>* advance,
                  std::unique_ptr<gpio::LineGroup>* trigger, std::unique_ptr<gpio::LineGroup>* led) {
  struct Want {
    Role role;
    std::vector<gpio::LineSpec> lines;
    std::unique_ptr<gpio::LineGroup>* slot;
  };
  // Light sources first: if a later request fails, at least they were requested (and are off).
  const Want wants[] = {
      {Role::IlluminationLed, {board.illuminationLed}, led},
      {Role::ProjectorEnable, {board.projectorEnable}, enable},
      {Role::ProjectorAdvance, {board.projectorAdvance}, advance},
      {Role::CameraTrigger, board.cameraTriggers, trigger},
  };
  for (const Want& w : wants) {
    const std::vector<int> safe(w.lines.size(), 0);
    auto g = backend.requestOutputs(w.lines, safe);
    if (!g) {
      return makeError(g.error().code, "board '" + board.name + "': cannot request " +
                                           std::string(board::roleName(w.role)) + ": " +
                                           g.error().message);
    }
    *w.slot = std::move(*g);
  }
  return {};
}

void sleepUntil(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// SCHED_FIFO / mlockall for the duration of one run, restored afterwards.
class RealtimeScope {
 public:
  RealtimeScope(const SequencerOptions& options, RealtimeStatus& status) {
    if (options.tryRealtime) {
      if (pthread_getschedparam(pthread_self(), &oldPolicy_, &oldParam_) == 0) {
        sched_param p{};
        p.sched_priority = std::clamp(options.realtimePriority, 1, 99);
        const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
        if (rc == 0) {
          status.schedFifo = changed_ = true;
        } else {
          status.detail += std::string("SCHED_FIFO not granted (") + std::strerror(rc) + "). ";
        }
      }
    }
    if (options.lockMemory) {
      if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
        status.memoryLocked = locked_ = true;
      } else {
        status.detail += std::string("mlockall not granted (") + std::strerror(errno) + "). ";
      }
    }
  }
  ~RealtimeScope() {
    if (changed_) pthread_setschedparam(pthread_self(), oldPolicy_, &oldParam_);
    if (locked_) munlockall();
  }
  RealtimeScope(const RealtimeScope&) = delete;
  RealtimeScope& operator=(const RealtimeScope&) = delete;

 private:
  int oldPolicy_ = SCHED_OTHER;
  sched_param oldParam_{};
  bool changed_ = false;
  bool locked_ = false;
};

std::string edgeName(const Schedule& s, std::size_t i) {
  const ScheduledEdge& e = s.edges[i];
  std::string name;
  if (e.frame >= 0) {
    name = "frame " + std::to_string(e.frame);
    for (const FrameSchedule& f : s.frames) {
      if (f.index != e.frame) continue;
      name += f.kind == FrameKind::Texture ? " (texture)" : " (pattern " + std::to_string(f.pattern) + ")";
    }
    name += ", ";
  }
  return name + "edge " + std::to_string(i) + " (" + std::string(board::roleName(e.role)) + " " +
         std::string(edgeKindName(e.kind)) + ")";
}

Status checkSchedule(const Schedule& s) {
  if (s.edges.empty()) return makeError(Errc::InvalidArgument, "schedule has no edges");
  for (std::size_t i = 0; i < s.edges.size(); ++i) {
    for (const After& a : s.edges[i].after) {
      if (a.edge >= i) {
        return makeError(Errc::InvalidArgument, "schedule edge " + std::to_string(i) +
                                                    " depends on a later edge " + std::to_string(a.edge));
      }
    }
  }
  for (const FrameSchedule& f : s.frames) {
    if (f.triggerEdge >= s.edges.size() || f.stableEndEdge >= s.edges.size()) {
      return makeError(Errc::InvalidArgument, "schedule frame " + std::to_string(f.index) +
                                                  " refers to a missing edge");
    }
    for (const After& a : f.stableBegin) {
      if (a.edge > f.triggerEdge) {
        return makeError(Errc::InvalidArgument, "schedule frame " + std::to_string(f.index) +
                                                    ": stable window begins after its trigger edge");
      }
    }
  }
  return {};
}

}  // namespace

JitterStats jitter(const std::vector<EdgeRecord>& edges) {
  JitterStats j;
  j.count = edges.size();
  if (edges.empty()) return j;
  std::vector<double> us;
  us.reserve(edges.size());
  for (const EdgeRecord& e : edges) us.push_back(static_cast<double>(e.latenessNs) / 1000.0);
  std::sort(us.begin(), us.end());
  double sum = 0;
  for (double v : us) sum += v;
  auto rank = [&](double p) {
    const auto k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(us.size())));
    return us[std::clamp<std::size_t>(k, 1, us.size()) - 1];
  };
  j.meanUs = sum / static_cast<double>(us.size());
  j.medianUs = rank(0.5);
  j.p99Us = rank(0.99);
  j.maxUs = us.back();
  return j;
}

Sequencer::Sequencer(gpio::GpioBackend& backend, board::BoardConfig board, SequencerOptions options)
    : backend_(backend), board_(std::move(board)), options_(options) {}

Sequencer::~Sequencer() {
  if (groups_) {
    if (Status s = safeAndRelease(); !s) {
      logger("gpio")->error("sequencer teardown: {}", s.error().what());
    }
  }
}

Status Sequencer::acquire() {
  if (Status v = board::validate(board_); !v) return v;
  auto g = std::make_unique<Groups>();
  g->triggerOn.assign(board_.cameraTriggers.size(), 1);
  g->triggerOff.assign(board_.cameraTriggers.size(), 0);
  groups_ = std::move(g);
  Status s = requestAll(backend_, board_, &groups_->enable, &groups_->advance, &groups_->trigger,
                        &groups_->led);
  if (!s) {
    (void)safeAndRelease();
    return s;
  }
  return {};
}

Status Sequencer::safeAndRelease() {
  if (!groups_) return {};
  Status first;
  // Light first (LED, projector), then the pulse lines.
  gpio::LineGroup* order[] = {groups_->led.get(), groups_->enable.get(), groups_->advance.get(),
                              groups_->trigger.get()};
  for (gpio::LineGroup* g : order) {
    if (!g || g->released()) continue;
    const std::vector<int> zeros(g->lines().size(), 0);
    auto r = g->set(zeros);
    if (!r && first) first = r.error();
    g->release();
  }
  groups_.reset();
  return first;
}

Result<ScanReport> Sequencer::run(const Schedule& s, const RunControl& control) {
  report_ = ScanReport{};
  report_.board = board_.name;
  report_.backend = std::string(backend_.name());
  auto log = logger("gpio");
  if (Status c = checkSchedule(s); !c) {
    report_.failure = c.error().what();
    return c.error();
  }
  if (groups_) (void)safeAndRelease();  // a previous run that escaped by an exception
  if (Status a = acquire(); !a) {
    report_.failure = a.error().what();
    log->error("{}", report_.failure);
    return a.error();
  }
  // The safe state also when an onEdge callback throws.
  struct Guard {
    Sequencer& self;
    ~Guard() { (void)self.safeAndRelease(); }
  } guard{*this};
  RealtimeScope rt(options_, report_.realtime);

  std::vector<std::int64_t> measured(s.edges.size(), 0);
  std::vector<int> triggerOf(s.edges.size(), -1);
  std::vector<int> endOf(s.edges.size(), -1);
  report_.frames.resize(s.frames.size());
  for (std::size_t f = 0; f < s.frames.size(); ++f) {
    triggerOf[s.frames[f].triggerEdge] = static_cast<int>(f);
    endOf[s.frames[f].stableEndEdge] = static_cast<int>(f);
    report_.frames[f].index = s.frames[f].index;
    report_.frames[f].kind = s.frames[f].kind;
    report_.frames[f].pattern = s.frames[f].pattern;
  }
  report_.edges.reserve(s.edges.size());
  const std::int64_t tolNs = board_.tolerances.maxLatenessUs * 1000;

  auto fault = [&](Errc code, const std::string& what) -> Error {
    Status safe = safeAndRelease();
    std::string msg = what + (safe ? "; safe state driven, lines released"
                                   : "; driving the safe state ALSO failed: " + safe.error().message);
    report_.endNs = gpio::monotonicNs();
    report_.lateness = jitter(report_.edges);
    Error e = makeError(code, "board '" + board_.name + "': " + msg);
    report_.failure = e.what();
    log->error("scan failed: {}", report_.failure);
    return e;
  };
  auto aborted = [&] { return control.abort && control.abort->load(std::memory_order_acquire); };

  report_.startNs = gpio::monotonicNs() + options_.startLeadUs * 1000;
  for (std::size_t i = 0; i < s.edges.size(); ++i) {
    const ScheduledEdge& e = s.edges[i];
    if (aborted()) return fault(Errc::Aborted, "aborted by the caller before " + edgeName(s, i));
    const std::int64_t nominal = report_.startNs + e.nominalUs * 1000;
    std::int64_t deadline = nominal;
    for (const After& a : e.after) deadline = std::max(deadline, measured[a.edge] + a.gapUs * 1000);
    sleepUntil(deadline);
    if (aborted()) return fault(Errc::Aborted, "aborted by the caller before " + edgeName(s, i));
    const std::int64_t woke = gpio::monotonicNs();
    if (woke - deadline > tolNs) {
      return fault(Errc::DeadlineMissed,
                   "woke " + std::to_string((woke - deadline) / 1000) + " µs after the deadline of " +
                       edgeName(s, i) + " (tolerance " + std::to_string(board_.tolerances.maxLatenessUs) +
                       " µs); the edge was not written");
    }
    gpio::LineGroup* g = groups_->group(e.role);
    auto t = g->set(groups_->values(e.role, e.value));
    if (!t) return fault(t.error().code, edgeName(s, i) + ": " + t.error().message);
    measured[i] = *t;

    EdgeRecord rec;
    rec.index = i;
    rec.kind = e.kind;
    rec.role = e.role;
    rec.value = e.value;
    rec.frame = e.frame;
    rec.nominalNs = nominal;
    rec.deadlineNs = deadline;
    rec.measuredNs = *t;
    rec.latenessNs = *t - deadline;
    report_.edges.push_back(rec);
    if (const int f = triggerOf[i]; f >= 0) {
      FrameRecord& fr = report_.frames[static_cast<std::size_t>(f)];
      fr.triggerNs = *t;
      fr.exposureEndNs = *t + s.frames[static_cast<std::size_t>(f)].exposureUs * 1000;
      for (const After& a : s.frames[static_cast<std::size_t>(f)].stableBegin) {
        fr.stableBeginNs = std::max(fr.stableBeginNs, measured[a.edge] + a.gapUs * 1000);
      }
    }
    if (const int f = endOf[i]; f >= 0) report_.frames[static_cast<std::size_t>(f)].stableEndNs = *t;
    if (rec.latenessNs > tolNs) {
      return fault(Errc::DeadlineMissed,
                   edgeName(s, i) + " written " + std::to_string(rec.latenessNs / 1000) +
                       " µs after its deadline (tolerance " +
                       std::to_string(board_.tolerances.maxLatenessUs) + " µs)");
    }
    if (control.onEdge) control.onEdge(rec);
  }
  Status safe = safeAndRelease();
  report_.endNs = gpio::monotonicNs();
  report_.lateness = jitter(report_.edges);
  if (!safe) {
    Error e = makeError(safe.error().code, "board '" + board_.name +
                                               "': scan done but driving the safe state failed: " +
                                               safe.error().message);
    report_.failure = e.what();
    return e;
  }
  report_.completed = true;
  log->debug("scan done on board '{}': {} edges, lateness median {:.1f} µs, p99 {:.1f} µs, max {:.1f} µs",
             board_.name, report_.lateness.count, report_.lateness.medianUs, report_.lateness.p99Us,
             report_.lateness.maxUs);
  return report_;
}

Status driveSafeState(gpio::GpioBackend& backend, const board::BoardConfig& board) {
  if (Status v = board::validate(board); !v) return v;
  std::unique_ptr<gpio::LineGroup> enable, advance, trigger, led;
  Status s = requestAll(backend, board, &enable, &advance, &trigger, &led);
  // Requesting drives each line to 0 already; write it again for backends that keep levels.
  Status first = s;
  for (auto* g : {&led, &enable, &advance, &trigger}) {
    if (!*g) continue;
    const std::vector<int> zeros((*g)->lines().size(), 0);
    auto r = (*g)->set(zeros);
    if (!r && first) first = r.error();
    (*g)->release();
  }
  return first;
}

}  // namespace facebooth::sequencer
