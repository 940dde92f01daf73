#include "facebooth/gpio/gpiod_backend.hpp"

#include <gpiod.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <memory>

namespace facebooth::gpio {
namespace {

constexpr std::size_t kMaxConsumerChars = 31;  // GPIO_MAX_NAME_SIZE (32) minus the terminator

struct ChipCloser {
  void operator()(gpiod_chip* c) const {
    if (c) gpiod_chip_close(c);
  }
};
using ChipPtr = std::unique_ptr<gpiod_chip, ChipCloser>;

std::string presentChips() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string n = entry.path().filename().string();
    if (n.rfind("gpiochip", 0) == 0) names.push_back(n);
  }
  std::sort(names.begin(), names.end());
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s.empty() ? "none" : s;
}

Error permissionError(const std::string& what) {
  return makeError(Errc::Io, what + ": permission denied; the user needs read/write access to "
                                    "/dev/gpiochip* (gpio group, see firmware/board/udev)");
}

Result<ChipPtr> openChip(const std::string& chip) {
  errno = 0;
  gpiod_chip* c = gpiod_chip_open_lookup(chip.c_str());
  if (c) return ChipPtr(c);
  const int err = errno;
  if (err == EACCES || err == EPERM) return permissionError("opening GPIO chip '" + chip + "'");
  if (err == 0 || err == ENOENT || err == ENODEV || err == ENOTTY || err == ENXIO ||
      err == EINVAL) {
    return makeError(Errc::NotFound, "GPIO chip '" + chip +
                                         "' not found (looked up as name, number, label and "
                                         "path; chips present: " + presentChips() + ")");
  }
  return makeError(Errc::Io, "cannot open GPIO chip '" + chip + "': " + std::strerror(err));
}

std::string describeAll(std::span<const LineSpec> lines) {
  if (lines.size() == 1) return describe(lines.front());
  std::string offsets;
  std::string labels;
  for (const LineSpec& l : lines) {
    offsets += (offsets.empty() ? "" : ",") + std::to_string(l.offset);
    labels += (labels.empty() ? "" : ", ") + l.consumer;
  }
  return "lines " + offsets + " (" + labels + ") on " + lines.front().chip;
}

std::string requestConsumer(std::span<const LineSpec> lines) {
  std::vector<std::string> distinct;
  for (const LineSpec& l : lines) {
    if (std::find(distinct.begin(), distinct.end(), l.consumer) == distinct.end()) {
      distinct.push_back(l.consumer);
    }
  }
  std::string s;
  for (const std::string& d : distinct) s += (s.empty() ? "" : "+") + d;
  if (s.empty()) s = "facebooth";
  if (s.size() > kMaxConsumerChars) s.resize(kMaxConsumerChars);
  return s;
}

class GpiodLineGroup final : public LineGroup {
 public:
  GpiodLineGroup(ChipPtr chip, const gpiod_line_bulk& bulk, std::vector<LineSpec> lines)
      : chip_(std::move(chip)), bulk_(bulk), lines_(std::move(lines)), scratch_(lines_.size()) {}
  ~GpiodLineGroup() override { release(); }

  std::span<const LineSpec> lines() const override { return lines_; }

  Result<std::int64_t> set(std::span<const int> values) override {
    if (!chip_) return makeError(Errc::InvalidArgument, "set() on released " + describeAll(lines_));
    if (values.size() != lines_.size()) {
      return makeError(Errc::InvalidArgument, "set() with " + std::to_string(values.size()) +
                                                  " values for " + describeAll(lines_));
    }
    for (std::size_t i = 0; i < values.size(); ++i) {
      scratch_[i] = (values[i] != 0) != lines_[i].activeLow ? 1 : 0;
    }
    if (gpiod_line_set_value_bulk(&bulk_, scratch_.data()) < 0) {
      const int err = errno;
      return makeError(Errc::Io, "write to " + describeAll(lines_) + " failed: " + std::strerror(err));
    }
    return monotonicNs();
  }

  Result<std::vector<int>> get() override {
    if (!chip_) return makeError(Errc::InvalidArgument, "get() on released " + describeAll(lines_));
    if (gpiod_line_get_value_bulk(&bulk_, scratch_.data()) < 0) {
      const int err = errno;
      return makeError(Errc::Io, "read of " + describeAll(lines_) + " failed: " + std::strerror(err));
    }
    std::vector<int> values(lines_.size());
    for (std::size_t i = 0; i < values.size(); ++i) {
      values[i] = (scratch_[i] != 0) != lines_[i].activeLow ? 1 : 0;
    }
    return values;
  }

  void release() override {
    if (!chip_) return;
    gpiod_line_release_bulk(&bulk_);
    chip_.reset();  // closing the chip frees the line objects the bulk points to
  }
  bool released() const override { return !chip_; }

 private:
  ChipPtr chip_;
  gpiod_line_bulk bulk_;
  std::vector<LineSpec> lines_;
  std::vector<int> scratch_;
};

}  // namespace

Result<std::unique_ptr<LineGroup>> GpiodBackend::requestOutputs(std::span<const LineSpec> lines,
                                                                std::span<const int> initial) {
  if (Status s = validateRequest(lines, initial); !s) return s.error();
  if (lines.size() > GPIOD_LINE_BULK_MAX_LINES) {
    return makeError(Errc::InvalidArgument, describeAll(lines) + ": more than " +
                                                std::to_string(GPIOD_LINE_BULK_MAX_LINES) +
                                                " lines in one request");
  }
  auto chip = openChip(lines.front().chip);
  if (!chip) return chip.error();
  const unsigned count = gpiod_chip_num_lines(chip->get());
  for (const LineSpec& l : lines) {
    if (l.offset >= count) {
      return makeError(Errc::InvalidArgument, describe(l) + " does not exist: the chip has " +
                                                  std::to_string(count) + " lines");
    }
  }
  std::vector<unsigned> offsets;
  std::vector<int> levels;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    offsets.push_back(lines[i].offset);
    levels.push_back((initial[i] != 0) != lines[i].activeLow ? 1 : 0);
  }
  gpiod_line_bulk bulk;
  gpiod_line_bulk_init(&bulk);
  if (gpiod_chip_get_lines(chip->get(), offsets.data(), static_cast<unsigned>(offsets.size()),
                           &bulk) < 0) {
    const int err = errno;
    return makeError(Errc::Io, "cannot look up " + describeAll(lines) + ": " + std::strerror(err));
  }
  const std::string consumer = requestConsumer(lines);
  if (gpiod_line_request_bulk_output_flags(&bulk, consumer.c_str(), 0, levels.data()) < 0) {
    const int err = errno;
    if (err == EBUSY) {
      for (std::size_t i = 0; i < lines.size(); ++i) {
        gpiod_line* line = gpiod_line_bulk_get_line(&bulk, static_cast<unsigned>(i));
        if (gpiod_line_update(line) == 0 && gpiod_line_is_used(line)) {
          const char* by = gpiod_line_consumer(line);
          return makeError(Errc::Busy,
                           describe(lines[i]) + " is in use by " +
                               (by && *by ? std::string(by)
                                          : std::string("an unnamed user (the kernel or a "
                                                        "device-tree overlay?)")));
        }
      }
      return makeError(Errc::Busy, describeAll(lines) + " are in use");
    }
    if (err == EACCES || err == EPERM) return permissionError("requesting " + describeAll(lines));
    return makeError(Errc::Io, "requesting " + describeAll(lines) + " as outputs failed: " +
                                   std::strerror(err));
  }
  return std::unique_ptr<LineGroup>(new GpiodLineGroup(
      std::move(*chip), bulk, std::vector<LineSpec>(lines.begin(), lines.end())));
}

Result<std::string> chipLabel(const std::string& chip) {
  auto c = openChip(chip);
  if (!c) return c.error();
  const char* label = gpiod_chip_label(c->get());
  return std::string(label ? label : "");
}

Result<unsigned> chipLineCount(const std::string& chip) {
  auto c = openChip(chip);
  if (!c) return c.error();
  return gpiod_chip_num_lines(c->get());
}

}  // namespace facebooth::gpio
