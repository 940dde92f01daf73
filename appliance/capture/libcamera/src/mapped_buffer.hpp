// Private: a libcamera FrameBuffer's planes mapped read-only into this process (munmap on destruction).
#pragma once

#include "facebooth/core/result.hpp"

#include <libcamera/framebuffer.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace facebooth::capture::lc {

class MappedBuffer {
 public:
  // Maps every dmabuf the buffer's planes live in, once per fd (planes may share one fd at different
  // offsets), and checks each plane lies inside its dmabuf. Errc::Io if mmap fails, Errc::Corrupt if a
  // plane reaches past its dmabuf's end. `name` prefixes the messages.
  static Result<MappedBuffer> map(const libcamera::FrameBuffer& buffer, std::string_view name);

  MappedBuffer() = default;
  MappedBuffer(MappedBuffer&& other) noexcept;
  MappedBuffer& operator=(MappedBuffer&& other) noexcept;
  MappedBuffer(const MappedBuffer&) = delete;
  MappedBuffer& operator=(const MappedBuffer&) = delete;
  ~MappedBuffer();

  // Plane i's bytes (its full length; the metadata's bytesused says how many the driver filled).
  std::span<const std::uint8_t> plane(std::size_t i) const { return planes_.at(i); }
  std::size_t planeCount() const { return planes_.size(); }

 private:
  struct Mapping {
    void* address = nullptr;
    std::size_t length = 0;
  };
  void unmap();

  std::vector<Mapping> mappings_;
  std::vector<std::span<const std::uint8_t>> planes_;
};

}  // namespace facebooth::capture::lc
