#include "format_map.hpp"

#include <algorithm>

namespace facebooth::capture::lc {

namespace fmt = libcamera::formats;

std::optional<MemoryLayout> memoryLayout(const libcamera::PixelFormat& format) {
  if (format == fmt::R8) return MemoryLayout::Gray8;
  if (format == fmt::R10) return MemoryLayout::Gray10;
  if (format == fmt::R12) return MemoryLayout::Gray12;
  if (format == kR16) return MemoryLayout::Gray16;
  if (format == fmt::R10_CSI2P) return MemoryLayout::Gray10Csi2;
  if (format == kR12Csi2p) return MemoryLayout::Gray12Csi2;
  if (format == fmt::BGR888) return MemoryLayout::Rgb24;
  if (format == fmt::RGB888) return MemoryLayout::Bgr24;
  if (format == fmt::XBGR8888) return MemoryLayout::Rgbx32;
  if (format == fmt::XRGB8888) return MemoryLayout::Bgrx32;
  return std::nullopt;
}

std::vector<libcamera::PixelFormat> preferredFormats(PixelFormat requested) {
  switch (requested) {
    case PixelFormat::Mono8: return {fmt::R8, fmt::R10_CSI2P, fmt::R10, kR12Csi2p, fmt::R12, kR16};
    case PixelFormat::Mono16: return {fmt::R10_CSI2P, fmt::R10, kR12Csi2p, fmt::R12, kR16};
    case PixelFormat::Rgb8: return {fmt::BGR888, fmt::RGB888, fmt::XBGR8888, fmt::XRGB8888};
  }
  return {};
}

std::optional<libcamera::PixelFormat> chooseFormat(PixelFormat requested,
                                                   const std::vector<libcamera::PixelFormat>& offered) {
  for (const libcamera::PixelFormat& f : preferredFormats(requested))
    if (std::find(offered.begin(), offered.end(), f) != offered.end()) return f;
  return std::nullopt;
}

std::vector<libcamera::StreamRole> candidateRoles(PixelFormat requested) {
  if (requested == PixelFormat::Rgb8) return {libcamera::StreamRole::StillCapture, libcamera::StreamRole::Viewfinder};
  return {libcamera::StreamRole::Raw, libcamera::StreamRole::Viewfinder};
}

std::string formatNames(const std::vector<libcamera::PixelFormat>& formats) {
  if (formats.empty()) return "none";
  std::string out;
  for (const libcamera::PixelFormat& f : formats) {
    if (!out.empty()) out += ", ";
    out += f.toString();
  }
  return out;
}

}  // namespace facebooth::capture::lc
