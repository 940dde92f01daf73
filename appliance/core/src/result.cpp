#include "facebooth/core/result.hpp"

namespace facebooth {

std::string_view errcName(Errc code) {
  switch (code) {
    case Errc::InvalidArgument: return "invalid argument";
    case Errc::NotFound: return "not found";
    case Errc::Busy: return "busy";
    case Errc::Io: return "I/O error";
    case Errc::Timeout: return "timeout";
    case Errc::DeadlineMissed: return "deadline missed";
    case Errc::Aborted: return "aborted";
    case Errc::Unsupported: return "unsupported";
    case Errc::Corrupt: return "corrupt data";
    case Errc::HardwareFault: return "hardware fault";
  }
  return "unknown error";
}

}  // namespace facebooth
