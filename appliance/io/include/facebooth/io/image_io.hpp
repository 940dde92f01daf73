// Image files (PNG, JPEG) for textures, photos and debug output; RGB in memory, atomic writes.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>

namespace facebooth::io {

// Reads a PNG or JPEG (anything OpenCV imgcodecs decodes) as an 8-bit, 3-channel RGB image
// (CV_8UC3, R first; OpenCV's native BGR order is swapped here). Grey images are expanded to
// three channels, alpha is dropped, 16-bit samples are reduced to 8 bits.
// \throw FileError when the file does not exist, is empty, or is not a decodable image.
cv::Mat readImage(const std::filesystem::path& path);

// Writes `image` as PNG (.png) or JPEG (.jpg/.jpeg, quality 95), atomically (see atomic_file.hpp).
// Accepted types: CV_8UC1 (grey), CV_8UC3 (RGB, R first), CV_8UC4 (RGBA), and CV_16UC1 for PNG.
// \throw FileError on an unsupported extension or pixel type, an empty image, or a failed write.
void writeImage(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace facebooth::io
