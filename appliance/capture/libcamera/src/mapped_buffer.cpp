#include "mapped_buffer.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <map>
#include <string>
#include <utility>

namespace facebooth::capture::lc {

Result<MappedBuffer> MappedBuffer::map(const libcamera::FrameBuffer& buffer, std::string_view name) {
  const std::string who(name);
  const auto& planes = buffer.planes();
  if (planes.empty()) return makeError(Errc::Corrupt, who + ": the frame buffer has no planes");

  // Extent needed per dmabuf fd, checked against the dmabuf's size.
  std::map<int, std::size_t> extent;
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const auto& p = planes[i];
    const int fd = p.fd.get();
    if (fd < 0) return makeError(Errc::Corrupt, who + ": plane " + std::to_string(i) + " has no dmabuf fd");
    if (p.offset == libcamera::FrameBuffer::Plane::kInvalidOffset)
      return makeError(Errc::Corrupt, who + ": plane " + std::to_string(i) + " has no offset");
    const std::size_t end = std::size_t{p.offset} + p.length;
    const off_t size = lseek(fd, 0, SEEK_END);
    if (size >= 0 && end > static_cast<std::size_t>(size))
      return makeError(Errc::Corrupt, who + ": plane " + std::to_string(i) + " ends at byte " + std::to_string(end) +
                                          " of a dmabuf of " + std::to_string(size) + " bytes");
    extent[fd] = std::max(extent[fd], end);
  }

  MappedBuffer mapped;
  std::map<int, const std::uint8_t*> base;
  for (const auto& [fd, length] : extent) {
    void* address = mmap(nullptr, length, PROT_READ, MAP_SHARED, fd, 0);
    if (address == MAP_FAILED)
      return makeError(Errc::Io, who + ": cannot mmap a " + std::to_string(length) + "-byte frame buffer: " +
                                     std::strerror(errno));
    mapped.mappings_.push_back(Mapping{address, length});
    base[fd] = static_cast<const std::uint8_t*>(address);
  }
  for (const auto& p : planes) mapped.planes_.emplace_back(base[p.fd.get()] + p.offset, p.length);
  return mapped;
}

MappedBuffer::MappedBuffer(MappedBuffer&& other) noexcept
    : mappings_(std::exchange(other.mappings_, {})), planes_(std::exchange(other.planes_, {})) {}

MappedBuffer& MappedBuffer::operator=(MappedBuffer&& other) noexcept {
  if (this != &other) {
    unmap();
    mappings_ = std::exchange(other.mappings_, {});
    planes_ = std::exchange(other.planes_, {});
  }
  return *this;
}

MappedBuffer::~MappedBuffer() { unmap(); }

void MappedBuffer::unmap() {
  for (const Mapping& m : mappings_) munmap(m.address, m.length);
  mappings_.clear();
  planes_.clear();
}

}  // namespace facebooth::capture::lc
