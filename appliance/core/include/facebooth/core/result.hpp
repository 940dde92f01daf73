// Result<T>: the error channel of the hardware and capture layers (no exceptions there).
#pragma once

#include <cassert>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace facebooth {

// What went wrong, coarse enough for a caller to decide (retry, report, abort).
enum class Errc {
  InvalidArgument,  // caller passed something malformed (a bad config value, an out-of-range index)
  NotFound,         // a chip, line, camera, file that should exist does not
  Busy,             // the resource is held by someone else (a GPIO line requested by another process)
  Io,               // the OS refused a read/write/ioctl
  Timeout,          // a frame or event did not arrive in time
  DeadlineMissed,   // a real-time deadline was missed beyond tolerance
  Aborted,          // the caller (or the operator) asked to stop
  Unsupported,      // the hardware cannot do what is asked (e.g. no external trigger)
  Corrupt,          // data is present but malformed
  HardwareFault,    // a device reported a fault or behaved inconsistently
};

std::string_view errcName(Errc code);

struct Error {
  Errc code;
  std::string message;  // one sentence a technician can act on; names the device/file involved

  std::string what() const { return std::string(errcName(code)) + ": " + message; }
};

// A value or an Error. Access to the wrong alternative is a programming error (asserted).
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}                 // NOLINT(google-explicit-constructor)
  Result(Error error) : v_(std::move(error)) {}             // NOLINT(google-explicit-constructor)

  bool ok() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return ok(); }

  T& value() & { assert(ok() && "Result::value() on an error"); return std::get<T>(v_); }
  const T& value() const& { assert(ok() && "Result::value() on an error"); return std::get<T>(v_); }
  T&& value() && { assert(ok() && "Result::value() on an error"); return std::get<T>(std::move(v_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const Error& error() const { assert(!ok() && "Result::error() on a value"); return std::get<Error>(v_); }

 private:
  std::variant<T, Error> v_;
};

// Result<void>: success or an Error.
template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : e_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return !e_.has_value(); }
  explicit operator bool() const { return ok(); }
  const Error& error() const { assert(!ok() && "Result::error() on success"); return *e_; }

 private:
  std::optional<Error> e_;
};

using Status = Result<void>;

inline Error makeError(Errc code, std::string message) { return Error{code, std::move(message)}; }

}  // namespace facebooth
