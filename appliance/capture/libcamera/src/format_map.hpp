// Private: which libcamera pixel formats and stream roles serve each facebooth PixelFormat.
#pragma once

#include "facebooth/capture/camera.hpp"
#include "facebooth/capture/libcamera/raw_unpack.hpp"

#include <libcamera/formats.h>
#include <libcamera/pixel_format.h>
#include <libcamera/stream.h>

#include <optional>
#include <string>
#include <vector>

namespace facebooth::capture::lc {

// Formats newer libcamera names (and the Raspberry Pi fork ships) that 0.0.3's formats.h lacks;
// same fourcc and modifier as upstream's R12_CSI2P and R16.
inline constexpr libcamera::PixelFormat kR12Csi2p{libcamera::formats::R12.fourcc(),
                                                  libcamera::formats::R10_CSI2P.modifier()};
inline constexpr libcamera::PixelFormat kR16{('R' << 0) | ('1' << 8) | ('6' << 16) | (' ' << 24), 0};

// The memory layout of a libcamera format, or nullopt for formats this backend does not unpack
// (Bayer, YUV, compressed).
std::optional<MemoryLayout> memoryLayout(const libcamera::PixelFormat& format);

// The libcamera formats that can deliver `requested`, most preferred first:
//  Mono8:  R8, then the 10/12/16-bit mono formats (their top 8 bits);
//  Mono16: R10_CSI2P, R10, R12_CSI2P, R12, R16 (an 8-bit source would not be 10/12-bit data);
//  Rgb8:   BGR888 (bytes R,G,B: a plain copy), RGB888, XBGR8888, XRGB8888.
std::vector<libcamera::PixelFormat> preferredFormats(PixelFormat requested);

// The first of preferredFormats(requested) that `offered` contains.
std::optional<libcamera::PixelFormat> chooseFormat(PixelFormat requested,
                                                   const std::vector<libcamera::PixelFormat>& offered);

// Stream roles to try, in order: Raw then Viewfinder for mono (pipelines without a raw path may offer
// R8 on a processed stream); StillCapture then Viewfinder for colour.
std::vector<libcamera::StreamRole> candidateRoles(PixelFormat requested);

// "R8, R10_CSI2P" (or "none").
std::string formatNames(const std::vector<libcamera::PixelFormat>& formats);

}  // namespace facebooth::capture::lc
