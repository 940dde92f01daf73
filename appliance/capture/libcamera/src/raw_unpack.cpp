#include "facebooth/capture/libcamera/raw_unpack.hpp"

#include <cstring>
#include <string>

namespace facebooth::capture::lc {

std::string_view memoryLayoutName(MemoryLayout layout) {
  switch (layout) {
    case MemoryLayout::Gray8: return "gray8";
    case MemoryLayout::Gray10: return "gray10";
    case MemoryLayout::Gray12: return "gray12";
    case MemoryLayout::Gray16: return "gray16";
    case MemoryLayout::Gray10Csi2: return "gray10-csi2p";
    case MemoryLayout::Gray12Csi2: return "gray12-csi2p";
    case MemoryLayout::Rgb24: return "rgb24";
    case MemoryLayout::Bgr24: return "bgr24";
    case MemoryLayout::Rgbx32: return "rgbx32";
    case MemoryLayout::Bgrx32: return "bgrx32";
  }
  return "unknown";
}

int significantBits(MemoryLayout layout) {
  switch (layout) {
    case MemoryLayout::Gray10:
    case MemoryLayout::Gray10Csi2: return 10;
    case MemoryLayout::Gray12:
    case MemoryLayout::Gray12Csi2: return 12;
    case MemoryLayout::Gray16: return 16;
    default: return 8;
  }
}

bool isMono(MemoryLayout layout) {
  switch (layout) {
    case MemoryLayout::Gray8:
    case MemoryLayout::Gray10:
    case MemoryLayout::Gray12:
    case MemoryLayout::Gray16:
    case MemoryLayout::Gray10Csi2:
    case MemoryLayout::Gray12Csi2: return true;
    default: return false;
  }
}

std::size_t minRowBytes(MemoryLayout layout, int width) {
  const auto w = static_cast<std::size_t>(width < 0 ? 0 : width);
  switch (layout) {
    case MemoryLayout::Gray8: return w;
    case MemoryLayout::Gray10:
    case MemoryLayout::Gray12:
    case MemoryLayout::Gray16: return 2 * w;
    case MemoryLayout::Gray10Csi2: return (w + 3) / 4 * 5;
    case MemoryLayout::Gray12Csi2: return (w + 1) / 2 * 3;
    case MemoryLayout::Rgb24:
    case MemoryLayout::Bgr24: return 3 * w;
    case MemoryLayout::Rgbx32:
    case MemoryLayout::Bgrx32: return 4 * w;
  }
  return 0;
}

namespace {

// Row converters: `src` is one row in `layout`, `dst` one row of the output Mat.

void rowGray16(const std::uint8_t* src, int width, int bits, bool toMono8, void* dst) {
  const auto mask = static_cast<std::uint16_t>(bits >= 16 ? 0xFFFF : (1u << bits) - 1u);
  const int shift = bits - 8;
  if (toMono8) {
    auto* out = static_cast<std::uint8_t*>(dst);
    for (int x = 0; x < width; ++x) {
      const auto v = static_cast<std::uint16_t>((src[2 * x] | (src[2 * x + 1] << 8)) & mask);
      out[x] = static_cast<std::uint8_t>(v >> shift);
    }
  } else {
    auto* out = static_cast<std::uint16_t*>(dst);
    for (int x = 0; x < width; ++x) out[x] = static_cast<std::uint16_t>((src[2 * x] | (src[2 * x + 1] << 8)) & mask);
  }
}

void rowCsi2Raw10(const std::uint8_t* src, int width, bool toMono8, void* dst) {
  if (toMono8) {  // the high 8 bits are bytes 0-3 of each group
    auto* out = static_cast<std::uint8_t*>(dst);
    int x = 0;
    for (; x + 4 <= width; x += 4, src += 5) std::memcpy(out + x, src, 4);
    for (int i = 0; x < width; ++x, ++i) out[x] = src[i];
    return;
  }
  auto* out = static_cast<std::uint16_t*>(dst);
  int x = 0;
  for (; x + 4 <= width; x += 4, src += 5) {
    const std::uint8_t low = src[4];
    out[x + 0] = static_cast<std::uint16_t>((src[0] << 2) | ((low >> 0) & 3));
    out[x + 1] = static_cast<std::uint16_t>((src[1] << 2) | ((low >> 2) & 3));
    out[x + 2] = static_cast<std::uint16_t>((src[2] << 2) | ((low >> 4) & 3));
    out[x + 3] = static_cast<std::uint16_t>((src[3] << 2) | ((low >> 6) & 3));
  }
  for (int i = 0; x < width; ++x, ++i) out[x] = static_cast<std::uint16_t>((src[i] << 2) | ((src[4] >> (2 * i)) & 3));
}

void rowCsi2Raw12(const std::uint8_t* src, int width, bool toMono8, void* dst) {
  if (toMono8) {
    auto* out = static_cast<std::uint8_t*>(dst);
    int x = 0;
    for (; x + 2 <= width; x += 2, src += 3) {
      out[x] = src[0];
      out[x + 1] = src[1];
    }
    if (x < width) out[x] = src[0];
    return;
  }
  auto* out = static_cast<std::uint16_t*>(dst);
  int x = 0;
  for (; x + 2 <= width; x += 2, src += 3) {
    out[x + 0] = static_cast<std::uint16_t>((src[0] << 4) | (src[2] & 0x0F));
    out[x + 1] = static_cast<std::uint16_t>((src[1] << 4) | (src[2] >> 4));
  }
  if (x < width) out[x] = static_cast<std::uint16_t>((src[0] << 4) | (src[2] & 0x0F));
}

void rowColour(const std::uint8_t* src, int width, int bytesPerPixel, bool swapRb, std::uint8_t* out) {
  if (bytesPerPixel == 3 && !swapRb) {
    std::memcpy(out, src, static_cast<std::size_t>(width) * 3);
    return;
  }
  const int r = swapRb ? 2 : 0;
  const int b = swapRb ? 0 : 2;
  for (int x = 0; x < width; ++x, src += bytesPerPixel, out += 3) {
    out[0] = src[r];
    out[1] = src[1];
    out[2] = src[b];
  }
}

}  // namespace

Result<cv::Mat> unpackImage(const RawImage& raw, PixelFormat output) {
  const std::string what = std::to_string(raw.width) + "x" + std::to_string(raw.height) + " " +
                           std::string(memoryLayoutName(raw.layout));
  if (raw.width <= 0 || raw.height <= 0)
    return makeError(Errc::InvalidArgument, "cannot unpack a " + what + " image: the size must be positive");
  const bool mono = isMono(raw.layout);
  if (mono != (output != PixelFormat::Rgb8))
    return makeError(Errc::InvalidArgument, "cannot unpack a " + what + " buffer into " +
                                                std::string(pixelFormatName(output)) +
                                                (mono ? ": mono data has no colour" : ": colour data is not mono"));
  const std::size_t rowBytes = minRowBytes(raw.layout, raw.width);
  if (raw.stride < rowBytes)
    return makeError(Errc::Corrupt, "a " + what + " buffer has stride " + std::to_string(raw.stride) +
                                        " bytes, less than the " + std::to_string(rowBytes) + " bytes of one row");
  const std::size_t needed = raw.stride * static_cast<std::size_t>(raw.height - 1) + rowBytes;
  if (raw.data.size() < needed)
    return makeError(Errc::Corrupt, "a " + what + " buffer holds " + std::to_string(raw.data.size()) +
                                        " bytes, the image needs " + std::to_string(needed) + " (stride " +
                                        std::to_string(raw.stride) + ")");

  const int type = output == PixelFormat::Rgb8 ? CV_8UC3 : output == PixelFormat::Mono16 ? CV_16UC1 : CV_8UC1;
  cv::Mat image(raw.height, raw.width, type);
  const bool toMono8 = output == PixelFormat::Mono8;
  for (int y = 0; y < raw.height; ++y) {
    const std::uint8_t* src = raw.data.data() + raw.stride * static_cast<std::size_t>(y);
    void* dst = image.ptr(y);
    switch (raw.layout) {
      case MemoryLayout::Gray8:
        if (toMono8) {
          std::memcpy(dst, src, rowBytes);
        } else {
          auto* out = static_cast<std::uint16_t*>(dst);
          for (int x = 0; x < raw.width; ++x) out[x] = src[x];
        }
        break;
      case MemoryLayout::Gray10:
      case MemoryLayout::Gray12:
      case MemoryLayout::Gray16: rowGray16(src, raw.width, significantBits(raw.layout), toMono8, dst); break;
      case MemoryLayout::Gray10Csi2: rowCsi2Raw10(src, raw.width, toMono8, dst); break;
      case MemoryLayout::Gray12Csi2: rowCsi2Raw12(src, raw.width, toMono8, dst); break;
      case MemoryLayout::Rgb24: rowColour(src, raw.width, 3, false, static_cast<std::uint8_t*>(dst)); break;
      case MemoryLayout::Bgr24: rowColour(src, raw.width, 3, true, static_cast<std::uint8_t*>(dst)); break;
      case MemoryLayout::Rgbx32: rowColour(src, raw.width, 4, false, static_cast<std::uint8_t*>(dst)); break;
      case MemoryLayout::Bgrx32: rowColour(src, raw.width, 4, true, static_cast<std::uint8_t*>(dst)); break;
    }
  }
  return image;
}

}  // namespace facebooth::capture::lc
