// Copies a camera buffer (any stride, packed or unpacked mono, 24/32-bit colour) into a cv::Mat.
#pragma once

#include "facebooth/capture/camera.hpp"
#include "facebooth/core/result.hpp"

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace facebooth::capture::lc {

// How the pixels of one row lie in memory (byte order as stored, not the DRM fourcc name).
enum class MemoryLayout {
  Gray8,       // 1 byte per pixel (libcamera R8)
  Gray10,      // 16-bit little-endian container, 10 significant low bits (R10)
  Gray12,      // 16-bit little-endian container, 12 significant low bits (R12)
  Gray16,      // 16-bit little-endian, all bits significant (R16)
  Gray10Csi2,  // MIPI CSI-2 RAW10: 4 pixels in 5 bytes, bytes 0-3 the high 8 bits, byte 4 the low 2 bits (R10_CSI2P)
  Gray12Csi2,  // MIPI CSI-2 RAW12: 2 pixels in 3 bytes, bytes 0-1 the high 8 bits, byte 2 the low 4 bits (R12_CSI2P)
  Rgb24,       // bytes R, G, B (libcamera BGR888)
  Bgr24,       // bytes B, G, R (libcamera RGB888: DRM names the 24-bit word, little-endian)
  Rgbx32,      // bytes R, G, B, X (libcamera XBGR8888)
  Bgrx32,      // bytes B, G, R, X (libcamera XRGB8888)
};

std::string_view memoryLayoutName(MemoryLayout layout);

// Significant bits per pixel of a mono layout (8, 10, 12, 16); 8 for the colour layouts (per channel).
int significantBits(MemoryLayout layout);

// Whether the layout is one of the Gray* layouts.
bool isMono(MemoryLayout layout);

// The fewest bytes one row of `width` pixels occupies (a CSI-2 packed row is whole groups: RAW10 5 bytes
// per 4 pixels, RAW12 3 bytes per 2 pixels, a partial last group padded).
std::size_t minRowBytes(MemoryLayout layout, int width);

// One buffer as the driver filled it.
struct RawImage {
  std::span<const std::uint8_t> data;  // the plane's bytes as mapped (bytesused of them)
  int width = 0;                       // pixels
  int height = 0;                      // pixels
  std::size_t stride = 0;              // bytes from the start of one row to the next (>= minRowBytes)
  MemoryLayout layout = MemoryLayout::Gray8;
};

// Copies `raw` into a new cv::Mat of `output`:
//  Mono8  (CV_8UC1): 8-bit data as-is; 10/12/16-bit data keeps its 8 most significant bits.
//  Mono16 (CV_16UC1): the sensor value in the low bits (10/12-bit data unshifted, upper bits cleared).
//  Rgb8   (CV_8UC3): R, G, B order whatever the memory order (BGR is swapped, the X byte dropped).
// Errors: Errc::InvalidArgument for a non-positive size or a mono/colour mismatch between `layout` and
// `output`; Errc::Corrupt when the stride is below the row size or the data is shorter than
// stride × (height − 1) + row size. O(width × height).
Result<cv::Mat> unpackImage(const RawImage& raw, PixelFormat output);

}  // namespace facebooth::capture::lc
