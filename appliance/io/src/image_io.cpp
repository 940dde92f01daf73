#include "facebooth/io/image_io.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/io/atomic_file.hpp"

#include <stb_image.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "formats.hpp"

namespace facebooth::io {

namespace fs = std::filesystem;

cv::Mat readImage(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw FileError(path, "image file does not exist");
  if (fs::is_directory(path, ec)) throw FileError(path, "is a folder, not an image file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "cannot open the image file for reading");
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) throw FileError(path, "image file is empty");
  cv::Mat bgr;
  try {
    bgr = cv::imdecode(bytes, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    throw FileError(path, std::string("cannot decode the image: ") + e.what());
  }
  if (bgr.empty()) {
    // What OpenCV has no codec for: TGA above all, a common texture format of scan and game-asset exports.
    int w = 0, h = 0, channels = 0;
    unsigned char* data =
        stbi_load_from_memory(bytes.data(), static_cast<int>(bytes.size()), &w, &h, &channels, 3 /* RGB */);
    if (!data)
      throw FileError(path, std::string("not a decodable image (PNG, JPEG, TIFF, BMP, TGA ... expected), or the file "
                                        "is truncated: ") +
                                stbi_failure_reason());
    cv::Mat rgb = cv::Mat(h, w, CV_8UC3, data).clone();
    stbi_image_free(data);
    return rgb;
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

void writeImage(const fs::path& path, const cv::Mat& image) {
  const std::string ext = detail::lowerExtension(path);
  const bool png = ext == ".png";
  if (!png && ext != ".jpg" && ext != ".jpeg")
    throw FileError(path, "unsupported image extension '" + ext + "' (use .png, .jpg or .jpeg)");
  if (image.empty()) throw FileError(path, "cannot write an empty image");
  cv::Mat native;
  switch (image.type()) {
    case CV_8UC1:
      native = image;
      break;
    case CV_8UC3:
      cv::cvtColor(image, native, cv::COLOR_RGB2BGR);
      break;
    case CV_8UC4:
      cv::cvtColor(image, native, png ? cv::COLOR_RGBA2BGRA : cv::COLOR_RGBA2BGR);
      break;
    case CV_16UC1:
      if (!png) throw FileError(path, "16-bit images can only be written as PNG");
      native = image;
      break;
    default:
      throw FileError(path, "unsupported pixel type (expected 8-bit grey/RGB/RGBA or 16-bit grey)");
  }
  std::vector<unsigned char> bytes;
  std::vector<int> params;
  if (!png) params = {cv::IMWRITE_JPEG_QUALITY, 95};
  bool ok = false;
  try {
    ok = cv::imencode(png ? ".png" : ".jpg", native, bytes, params);
  } catch (const cv::Exception& e) {
    throw FileError(path, std::string("cannot encode the image: ") + e.what());
  }
  if (!ok || bytes.empty()) throw FileError(path, "cannot encode the image");
  writeFileAtomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace facebooth::io
