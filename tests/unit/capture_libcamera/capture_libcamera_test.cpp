// Unit tests of the libcamera backend: unpacking, frame queue, trigger mode, clocks, locations, format
// choice, buffer mapping, and the provider on a machine without cameras.
#include "facebooth/capture/libcamera/camera_location.hpp"
#include "facebooth/capture/libcamera/frame_queue.hpp"
#include "facebooth/capture/libcamera/provider.hpp"
#include "facebooth/capture/libcamera/raw_unpack.hpp"
#include "facebooth/capture/libcamera/sensor_clock.hpp"
#include "facebooth/capture/libcamera/trigger_mode.hpp"
#include "format_map.hpp"
#include "mapped_buffer.hpp"

#include <gtest/gtest.h>
#include <libcamera/formats.h>
#include <sys/mman.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

namespace fs = std::filesystem;
using namespace facebooth;
using namespace facebooth::capture;
using lc::MemoryLayout;

namespace {

// Reference packers, written from the MIPI CSI-2 description independently of the unpacker.
std::vector<std::uint8_t> packRaw10Row(const std::vector<std::uint16_t>& px) {
  std::vector<std::uint8_t> out((px.size() + 3) / 4 * 5, 0);
  for (std::size_t i = 0; i < px.size(); ++i) {
    const std::size_t g = i / 4 * 5;
    out[g + i % 4] = static_cast<std::uint8_t>(px[i] >> 2);
    out[g + 4] |= static_cast<std::uint8_t>((px[i] & 3) << (2 * (i % 4)));
  }
  return out;
}

std::vector<std::uint8_t> packRaw12Row(const std::vector<std::uint16_t>& px) {
  std::vector<std::uint8_t> out((px.size() + 1) / 2 * 3, 0);
  for (std::size_t i = 0; i < px.size(); ++i) {
    const std::size_t g = i / 2 * 3;
    out[g + i % 2] = static_cast<std::uint8_t>(px[i] >> 4);
    out[g + 2] |= static_cast<std::uint8_t>((px[i] & 0xF) << (4 * (i % 2)));
  }
  return out;
}

struct Packed {
  std::vector<std::uint16_t> values;  // row-major, width × height
  std::vector<std::uint8_t> bytes;
  std::size_t stride = 0;
};

// Random `bits`-bit image packed per `layout` into rows of `stride` bytes, padding filled with 0xAB.
Packed makePacked(MemoryLayout layout, int width, int height, std::size_t padding, unsigned seed) {
  const int bits = lc::significantBits(layout);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> dist(0, (1 << bits) - 1);
  Packed p;
  p.stride = lc::minRowBytes(layout, width) + padding;
  p.bytes.assign(p.stride * static_cast<std::size_t>(height), 0xAB);
  for (int y = 0; y < height; ++y) {
    std::vector<std::uint16_t> row(static_cast<std::size_t>(width));
    for (auto& v : row) v = static_cast<std::uint16_t>(dist(rng));
    p.values.insert(p.values.end(), row.begin(), row.end());
    std::vector<std::uint8_t> packed;
    if (layout == MemoryLayout::Gray10Csi2) packed = packRaw10Row(row);
    else if (layout == MemoryLayout::Gray12Csi2) packed = packRaw12Row(row);
    else if (layout == MemoryLayout::Gray8) packed.assign(row.begin(), row.end());
    else
      for (std::uint16_t v : row) {
        // 16-bit containers: garbage above the significant bits must be masked away
        const auto junk = static_cast<std::uint16_t>(bits < 16 ? (0xA000 & ~((1u << bits) - 1u)) : 0);
        packed.push_back(static_cast<std::uint8_t>((v | junk) & 0xFF));
        packed.push_back(static_cast<std::uint8_t>((v | junk) >> 8));
      }
    std::copy(packed.begin(), packed.end(), p.bytes.begin() + static_cast<std::ptrdiff_t>(p.stride * y));
  }
  return p;
}

lc::RawImage view(const Packed& p, int width, int height, MemoryLayout layout) {
  return lc::RawImage{p.bytes, width, height, p.stride, layout};
}

Frame frameWithSequence(std::uint64_t seq) {
  Frame f;
  f.sequence = seq;
  return f;
}

// A throw-away sysfs root per test.
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/facebooth_lc_XXXXXX";
    path_ = mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }
  void write(const fs::path& rel, const std::string& text) const {
    fs::create_directories((path_ / rel).parent_path());
    std::ofstream(path_ / rel) << text;
  }

 private:
  fs::path path_;
};

}  // namespace

// ---- unpacking --------------------------------------------------------------------------------------

TEST(RawUnpack, RowBytesFollowCsi2Grouping) {
  EXPECT_EQ(lc::minRowBytes(MemoryLayout::Gray10Csi2, 1456), 1820u);
  EXPECT_EQ(lc::minRowBytes(MemoryLayout::Gray10Csi2, 5), 10u);  // a partial group is a whole group
  EXPECT_EQ(lc::minRowBytes(MemoryLayout::Gray12Csi2, 5), 9u);
  EXPECT_EQ(lc::minRowBytes(MemoryLayout::Gray10, 7), 14u);
  EXPECT_EQ(lc::minRowBytes(MemoryLayout::Bgrx32, 3), 12u);
}

TEST(RawUnpack, PackedMonoRoundTripsThroughEveryLayoutWithPaddedStride) {
  for (MemoryLayout layout : {MemoryLayout::Gray8, MemoryLayout::Gray10, MemoryLayout::Gray12, MemoryLayout::Gray16,
                              MemoryLayout::Gray10Csi2, MemoryLayout::Gray12Csi2}) {
    for (int width : {1456, 7, 6, 5, 1}) {
      SCOPED_TRACE(std::string(lc::memoryLayoutName(layout)) + " width " + std::to_string(width));
      const int height = 9;
      const Packed p = makePacked(layout, width, height, 27, static_cast<unsigned>(width));
      const int bits = lc::significantBits(layout);

      Result<cv::Mat> m16 = lc::unpackImage(view(p, width, height, layout), PixelFormat::Mono16);
      ASSERT_TRUE(m16.ok()) << m16.error().what();
      ASSERT_EQ(m16->type(), CV_16UC1);
      Result<cv::Mat> m8 = lc::unpackImage(view(p, width, height, layout), PixelFormat::Mono8);
      ASSERT_TRUE(m8.ok()) << m8.error().what();
      ASSERT_EQ(m8->type(), CV_8UC1);
      ASSERT_EQ(m8->cols, width);
      ASSERT_EQ(m8->rows, height);
      int mismatches = 0;
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
          const std::uint16_t v = p.values[static_cast<std::size_t>(y * width + x)];
          mismatches += m16->at<std::uint16_t>(y, x) != v;
          mismatches += m8->at<std::uint8_t>(y, x) != static_cast<std::uint8_t>(v >> (bits - 8));
        }
      EXPECT_EQ(mismatches, 0);
    }
  }
}

TEST(RawUnpack, Raw10KnownBytes) {
  // Pixels 0x3FF, 0x000, 0x155, 0x2AA: high bytes FF 00 55 AA, low bits 11 00 01 10 -> 0b10'01'00'11.
  const std::vector<std::uint8_t> bytes{0xFF, 0x00, 0x55, 0xAA, 0b10010011};
  Result<cv::Mat> m = lc::unpackImage({bytes, 4, 1, 5, MemoryLayout::Gray10Csi2}, PixelFormat::Mono16);
  ASSERT_TRUE(m.ok()) << m.error().what();
  EXPECT_EQ(m->at<std::uint16_t>(0, 0), 0x3FF);
  EXPECT_EQ(m->at<std::uint16_t>(0, 1), 0x000);
  EXPECT_EQ(m->at<std::uint16_t>(0, 2), 0x155);
  EXPECT_EQ(m->at<std::uint16_t>(0, 3), 0x2AA);
}

TEST(RawUnpack, ColourLayoutsComeOutRgb) {
  // One pixel R=10, G=20, B=30 in each memory order; a second pixel to catch a wrong step.
  struct Case {
    MemoryLayout layout;
    std::vector<std::uint8_t> bytes;
  };
  for (const Case& c : {Case{MemoryLayout::Rgb24, {10, 20, 30, 1, 2, 3}}, Case{MemoryLayout::Bgr24, {30, 20, 10, 3, 2, 1}},
                        Case{MemoryLayout::Rgbx32, {10, 20, 30, 99, 1, 2, 3, 99}},
                        Case{MemoryLayout::Bgrx32, {30, 20, 10, 99, 3, 2, 1, 99}}}) {
    SCOPED_TRACE(std::string(lc::memoryLayoutName(c.layout)));
    Result<cv::Mat> m = lc::unpackImage({c.bytes, 2, 1, c.bytes.size(), c.layout}, PixelFormat::Rgb8);
    ASSERT_TRUE(m.ok()) << m.error().what();
    ASSERT_EQ(m->type(), CV_8UC3);
    EXPECT_EQ(m->at<cv::Vec3b>(0, 0), cv::Vec3b(10, 20, 30));
    EXPECT_EQ(m->at<cv::Vec3b>(0, 1), cv::Vec3b(1, 2, 3));
  }
}

TEST(RawUnpack, ColourRespectsStride) {
  std::vector<std::uint8_t> bytes(2 * 8, 0xEE);  // 2 rows of 1 RGB pixel, stride 8
  bytes[0] = 1, bytes[1] = 2, bytes[2] = 3, bytes[8] = 4, bytes[9] = 5, bytes[10] = 6;
  Result<cv::Mat> m = lc::unpackImage({bytes, 1, 2, 8, MemoryLayout::Rgb24}, PixelFormat::Rgb8);
  ASSERT_TRUE(m.ok()) << m.error().what();
  EXPECT_EQ(m->at<cv::Vec3b>(1, 0), cv::Vec3b(4, 5, 6));
}

TEST(RawUnpack, BadInputIsAClearError) {
  const std::vector<std::uint8_t> bytes(100, 0);
  Result<cv::Mat> shortStride = lc::unpackImage({bytes, 8, 2, 9, MemoryLayout::Gray10Csi2}, PixelFormat::Mono16);
  ASSERT_FALSE(shortStride.ok());
  EXPECT_EQ(shortStride.error().code, Errc::Corrupt);
  EXPECT_NE(shortStride.error().message.find("stride 9"), std::string::npos) << shortStride.error().message;

  Result<cv::Mat> shortData = lc::unpackImage({bytes, 10, 11, 10, MemoryLayout::Gray8}, PixelFormat::Mono8);
  ASSERT_FALSE(shortData.ok());
  EXPECT_EQ(shortData.error().code, Errc::Corrupt);
  EXPECT_NE(shortData.error().message.find("needs 110"), std::string::npos) << shortData.error().message;
  // exactly enough: the last row needs no padding
  EXPECT_TRUE(lc::unpackImage({std::span(bytes).first(95), 5, 10, 10, MemoryLayout::Gray8}, PixelFormat::Mono8).ok());

  Result<cv::Mat> monoAsColour = lc::unpackImage({bytes, 2, 2, 2, MemoryLayout::Gray8}, PixelFormat::Rgb8);
  ASSERT_FALSE(monoAsColour.ok());
  EXPECT_EQ(monoAsColour.error().code, Errc::InvalidArgument);
  Result<cv::Mat> colourAsMono = lc::unpackImage({bytes, 2, 2, 6, MemoryLayout::Rgb24}, PixelFormat::Mono8);
  ASSERT_FALSE(colourAsMono.ok());
  EXPECT_EQ(colourAsMono.error().code, Errc::InvalidArgument);

  Result<cv::Mat> empty = lc::unpackImage({bytes, 0, 2, 2, MemoryLayout::Gray8}, PixelFormat::Mono8);
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().code, Errc::InvalidArgument);
}

// ---- frame queue -------------------------------------------------------------------------------------

TEST(FrameQueue, DeliversInOrderAndTimesOutWhenEmpty) {
  lc::FrameQueue q("camera test", 8);
  EXPECT_FALSE(q.pop(std::chrono::milliseconds(0)).has_value());
  q.push(frameWithSequence(1));
  q.push(makeError(Errc::HardwareFault, "frame 2 failed"));
  q.push(frameWithSequence(3));
  auto a = q.pop(std::chrono::milliseconds(0));
  ASSERT_TRUE(a && a->ok());
  EXPECT_EQ((*a)->sequence, 1u);
  auto b = q.pop(std::chrono::milliseconds(0));
  ASSERT_TRUE(b && !b->ok());
  EXPECT_EQ(b->error().code, Errc::HardwareFault);
  auto c = q.pop(std::chrono::milliseconds(0));
  ASSERT_TRUE(c && c->ok());
  EXPECT_EQ((*c)->sequence, 3u);
  EXPECT_FALSE(q.pop(std::chrono::milliseconds(5)).has_value());
}

TEST(FrameQueue, OverflowIsReportedInPlaceOfTheDroppedFrames) {
  lc::FrameQueue q("camera left", 2);
  for (std::uint64_t s = 0; s < 5; ++s) q.push(frameWithSequence(s));
  EXPECT_EQ(q.size(), 3u);  // two frames and one report
  EXPECT_EQ((*q.pop(std::chrono::milliseconds(0)))->sequence, 0u);
  q.push(frameWithSequence(5));  // room again: queued after the report
  EXPECT_EQ((*q.pop(std::chrono::milliseconds(0)))->sequence, 1u);
  auto report = q.pop(std::chrono::milliseconds(0));
  ASSERT_TRUE(report && !report->ok());
  EXPECT_EQ(report->error().code, Errc::DeadlineMissed);
  EXPECT_NE(report->error().message.find("camera left: 3 frame(s) dropped"), std::string::npos)
      << report->error().message;
  EXPECT_EQ((*q.pop(std::chrono::milliseconds(0)))->sequence, 5u);
  EXPECT_EQ(q.size(), 0u);
}

TEST(FrameQueue, ClearCountsEverythingDropped) {
  lc::FrameQueue q("camera c", 1);
  for (std::uint64_t s = 0; s < 4; ++s) q.push(frameWithSequence(s));
  EXPECT_EQ(q.clear(), 4u);
  EXPECT_FALSE(q.pop(std::chrono::milliseconds(0)).has_value());
  q.push(frameWithSequence(9));  // usable after clear
  EXPECT_EQ((*q.pop(std::chrono::milliseconds(0)))->sequence, 9u);
}

TEST(FrameQueue, CrossThreadDeliveryKeepsOrder) {
  lc::FrameQueue q("camera t", 4096);
  constexpr std::uint64_t kFrames = 2000;
  std::thread producer([&] {
    for (std::uint64_t s = 0; s < kFrames; ++s) q.push(frameWithSequence(s));
  });
  std::uint64_t expected = 0;
  while (expected < kFrames) {
    auto item = q.pop(std::chrono::seconds(30));  // generous: only a hang fails
    ASSERT_TRUE(item.has_value());
    ASSERT_TRUE(item->ok());
    ASSERT_EQ((*item)->sequence, expected);
    ++expected;
  }
  producer.join();
  EXPECT_EQ(q.size(), 0u);
}

TEST(FrameQueue, WaitingPopWakesOnPush) {
  lc::FrameQueue q("camera w", 4);
  std::thread producer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    q.push(frameWithSequence(42));
  });
  auto item = q.pop(std::chrono::seconds(30));
  producer.join();
  ASSERT_TRUE(item && item->ok());
  EXPECT_EQ((*item)->sequence, 42u);
}

// ---- trigger mode ------------------------------------------------------------------------------------

TEST(TriggerMode, Imx296ParameterOn) {
  TempDir sys;
  sys.write("module/imx296/parameters/trigger_mode", "1\n");
  const lc::TriggerState s = lc::triggerState("imx296", sys.path());
  EXPECT_EQ(s.mode, lc::TriggerMode::On);
  EXPECT_EQ(s.parameter, sys.path() / "module/imx296/parameters/trigger_mode");
  EXPECT_TRUE(lc::checkTriggerMode(s, true, "camera A").ok());
  Status freeRun = lc::checkTriggerMode(s, false, "camera A");
  ASSERT_FALSE(freeRun.ok());
  EXPECT_EQ(freeRun.error().code, Errc::Unsupported);
  EXPECT_NE(freeRun.error().message.find("echo 0 | sudo tee " + s.parameter.string()), std::string::npos)
      << freeRun.error().message;
}

TEST(TriggerMode, Imx296ParameterOffGivesTheInstruction) {
  TempDir sys;
  sys.write("module/imx296/parameters/trigger_mode", "0\n");
  const lc::TriggerState s = lc::triggerState("IMX296", sys.path());  // model case does not matter
  EXPECT_EQ(s.mode, lc::TriggerMode::Off);
  EXPECT_TRUE(lc::checkTriggerMode(s, false, "camera A").ok());
  Status st = lc::checkTriggerMode(s, true, "camera A");
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, Errc::Unsupported);
  const std::string& m = st.error().message;
  EXPECT_NE(m.find("camera A"), std::string::npos) << m;
  EXPECT_NE(m.find("echo 1 | sudo tee " + s.parameter.string()), std::string::npos) << m;
  EXPECT_NE(m.find("options imx296 trigger_mode=1"), std::string::npos) << m;
}

TEST(TriggerMode, OddValueIsOffWithTheValueNamed) {
  TempDir sys;
  sys.write("module/imx296/parameters/trigger_mode", "Y\n");
  const lc::TriggerState s = lc::triggerState("imx296", sys.path());
  EXPECT_EQ(s.mode, lc::TriggerMode::Off);
  EXPECT_NE(s.detail.find("'Y'"), std::string::npos) << s.detail;
}

TEST(TriggerMode, Imx296WithoutParameterIsNotSupported) {
  TempDir sys;  // no module directory: the mainline driver, or the module not loaded
  const lc::TriggerState s = lc::triggerState("imx296", sys.path());
  EXPECT_EQ(s.mode, lc::TriggerMode::NotSupported);
  Status st = lc::checkTriggerMode(s, true, "camera A");
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, Errc::Unsupported);
  EXPECT_NE(st.error().message.find("does not exist"), std::string::npos) << st.error().message;
  EXPECT_TRUE(lc::checkTriggerMode(s, false, "camera A").ok());
}

TEST(TriggerMode, OtherSensorsHaveNoTrigger) {
  TempDir sys;
  sys.write("module/imx296/parameters/trigger_mode", "1\n");  // irrelevant to an imx477
  const lc::TriggerState s = lc::triggerState("imx477", sys.path());
  EXPECT_EQ(s.mode, lc::TriggerMode::NotSupported);
  EXPECT_TRUE(s.parameter.empty());
  EXPECT_TRUE(lc::checkTriggerMode(s, false, "camera T").ok());
  Status st = lc::checkTriggerMode(s, true, "camera T");
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("imx477"), std::string::npos) << st.error().message;
}

// ---- sensor clock ------------------------------------------------------------------------------------

TEST(SensorClock, TellsTheClockByAgeAndConverts) {
  const lc::ClockSample now{100'000'000'000, 160'000'000'000, 1'700'000'000'000'000'000};
  const std::int64_t age = 2'000'000;  // 2 ms
  EXPECT_EQ(lc::classifyTimestamp(now.monotonicNs - age, now), lc::SensorClock::Monotonic);
  EXPECT_EQ(lc::classifyTimestamp(now.boottimeNs - age, now), lc::SensorClock::Boottime);
  EXPECT_EQ(lc::classifyTimestamp(now.realtimeNs - age, now), lc::SensorClock::Realtime);
  EXPECT_EQ(lc::toMonotonicNs(now.boottimeNs - age, lc::SensorClock::Boottime, now), now.monotonicNs - age);
  EXPECT_EQ(lc::toMonotonicNs(now.realtimeNs - age, lc::SensorClock::Realtime, now), now.monotonicNs - age);
  EXPECT_EQ(lc::toMonotonicNs(now.monotonicNs - age, lc::SensorClock::Monotonic, now), now.monotonicNs - age);
  // in the future, or older than the limit, on every clock
  EXPECT_EQ(lc::classifyTimestamp(now.monotonicNs + age, {now.monotonicNs, now.monotonicNs, now.monotonicNs}),
            lc::SensorClock::Unknown);
  EXPECT_EQ(lc::classifyTimestamp(now.monotonicNs - 10'000'000'000, now, 5'000'000'000), lc::SensorClock::Unknown);
}

TEST(SensorClock, NeverSleptMachinePrefersMonotonic) {
  const lc::ClockSample now{50'000'000'000, 50'000'000'000, 1'700'000'000'000'000'000};
  EXPECT_EQ(lc::classifyTimestamp(now.monotonicNs - 1000, now), lc::SensorClock::Monotonic);
}

TEST(SensorClock, LiveClocksClassifyAFreshMonotonicStamp) {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  const std::int64_t stamp = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  const lc::ClockSample now = lc::sampleClocks();
  EXPECT_GE(now.boottimeNs, now.monotonicNs);
  EXPECT_EQ(lc::classifyTimestamp(stamp, now), lc::SensorClock::Monotonic);
}

// ---- location ----------------------------------------------------------------------------------------

TEST(CameraLocation, RulesMapIdsAndAreValidated) {
  const std::vector<lc::LocationRule> rules{{"i2c@88000", "left"}, {"i2c@80000", "right"}, {"imx296", "centre"}};
  ASSERT_TRUE(lc::validateLocationRules(rules).ok());
  EXPECT_EQ(lc::cameraLocation("/base/axi/pcie@120000/rp1/i2c@88000/imx296@1a", rules), "left");  // first match
  EXPECT_EQ(lc::cameraLocation("/base/axi/pcie@120000/rp1/i2c@80000/imx296@1a", rules), "right");
  EXPECT_EQ(lc::cameraLocation("/base/soc/i2c0mux/i2c@1/imx296@1a", rules), "centre");
  EXPECT_EQ(lc::cameraLocation("/base/soc/i2c0mux/i2c@1/imx477@1a", rules), "");
  EXPECT_EQ(lc::cameraLocation("anything", {}), "");

  const std::vector<lc::LocationRule> american{{"i2c@1", "center"}};
  Status bad = lc::validateLocationRules(american);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, Errc::InvalidArgument);
  EXPECT_NE(bad.error().message.find("'center'"), std::string::npos) << bad.error().message;
  const std::vector<lc::LocationRule> empty{{"", "left"}};
  EXPECT_FALSE(lc::validateLocationRules(empty).ok());
}

// ---- format choice -----------------------------------------------------------------------------------

TEST(FormatMap, DrmByteOrderIsMapped) {
  namespace f = libcamera::formats;
  EXPECT_EQ(lc::memoryLayout(f::RGB888), MemoryLayout::Bgr24);  // DRM RGB888: bytes B, G, R
  EXPECT_EQ(lc::memoryLayout(f::BGR888), MemoryLayout::Rgb24);
  EXPECT_EQ(lc::memoryLayout(f::XRGB8888), MemoryLayout::Bgrx32);
  EXPECT_EQ(lc::memoryLayout(f::R10_CSI2P), MemoryLayout::Gray10Csi2);
  EXPECT_EQ(lc::memoryLayout(lc::kR12Csi2p), MemoryLayout::Gray12Csi2);
  EXPECT_EQ(lc::memoryLayout(f::R10), MemoryLayout::Gray10);  // same fourcc as R10_CSI2P, no modifier
  EXPECT_FALSE(lc::memoryLayout(f::SRGGB10_CSI2P).has_value());
  EXPECT_FALSE(lc::memoryLayout(f::YUV420).has_value());
}

TEST(FormatMap, EveryPreferredFormatUnpacksToItsRequest) {
  for (PixelFormat req : {PixelFormat::Mono8, PixelFormat::Mono16, PixelFormat::Rgb8}) {
    const auto prefs = lc::preferredFormats(req);
    ASSERT_FALSE(prefs.empty());
    for (const auto& f : prefs) {
      const auto layout = lc::memoryLayout(f);
      ASSERT_TRUE(layout.has_value()) << f.toString();
      EXPECT_EQ(lc::isMono(*layout), req != PixelFormat::Rgb8) << f.toString();
      if (req == PixelFormat::Mono16) {
        EXPECT_GT(lc::significantBits(*layout), 8) << f.toString();
      }
    }
  }
}

TEST(FormatMap, ChoosesThePreferredOfferedFormat) {
  namespace f = libcamera::formats;
  EXPECT_EQ(lc::chooseFormat(PixelFormat::Mono8, {f::SRGGB10_CSI2P, f::R10_CSI2P}), f::R10_CSI2P);
  EXPECT_EQ(lc::chooseFormat(PixelFormat::Mono8, {f::R10, f::R8}), f::R8);
  EXPECT_FALSE(lc::chooseFormat(PixelFormat::Mono16, {f::R8}).has_value());
  EXPECT_EQ(lc::chooseFormat(PixelFormat::Rgb8, {f::XRGB8888, f::RGB888}), f::RGB888);
  EXPECT_FALSE(lc::chooseFormat(PixelFormat::Rgb8, {f::YUYV, f::MJPEG}).has_value());
  EXPECT_EQ(lc::candidateRoles(PixelFormat::Mono16).front(), libcamera::StreamRole::Raw);
  EXPECT_EQ(lc::candidateRoles(PixelFormat::Rgb8).front(), libcamera::StreamRole::StillCapture);
  EXPECT_EQ(lc::formatNames({}), "none");
  EXPECT_EQ(lc::formatNames({f::R8, f::RGB888}), "R8, RGB888");
}

// ---- buffer mapping (a memfd stands in for the dmabuf) -------------------------------------------------

TEST(MappedBuffer, MapsPlanesSharingOneFdAndRejectsOverruns) {
  const int fd = memfd_create("facebooth-lc-test", 0);
  ASSERT_GE(fd, 0);
  std::vector<std::uint8_t> content(8192);
  for (std::size_t i = 0; i < content.size(); ++i) content[i] = static_cast<std::uint8_t>(i * 7);
  ASSERT_EQ(write(fd, content.data(), content.size()), static_cast<ssize_t>(content.size()));
  {
    libcamera::FrameBuffer::Plane p0{libcamera::SharedFD(fd), 0, 4096};
    libcamera::FrameBuffer::Plane p1{libcamera::SharedFD(fd), 4096, 4096};
    libcamera::FrameBuffer buffer({p0, p1});
    Result<lc::MappedBuffer> m = lc::MappedBuffer::map(buffer, "camera m");
    ASSERT_TRUE(m.ok()) << m.error().what();
    ASSERT_EQ(m->planeCount(), 2u);
    EXPECT_EQ(m->plane(0).size(), 4096u);
    EXPECT_EQ(m->plane(1)[0], content[4096]);
    EXPECT_EQ(m->plane(1)[4095], content[8191]);
    lc::MappedBuffer moved = std::move(m).value();  // ownership moves; one munmap
    EXPECT_EQ(moved.plane(0)[1], content[1]);
  }
  {
    libcamera::FrameBuffer::Plane past{libcamera::SharedFD(fd), 4096, 8192};
    libcamera::FrameBuffer buffer({past});
    Result<lc::MappedBuffer> m = lc::MappedBuffer::map(buffer, "camera m");
    ASSERT_FALSE(m.ok());
    EXPECT_EQ(m.error().code, Errc::Corrupt);
    EXPECT_NE(m.error().message.find("12288"), std::string::npos) << m.error().message;
  }
  {
    libcamera::FrameBuffer::Plane noFd{libcamera::SharedFD(), 0, 16};
    libcamera::FrameBuffer buffer({noFd});
    Result<lc::MappedBuffer> m = lc::MappedBuffer::map(buffer, "camera m");
    ASSERT_FALSE(m.ok());
    EXPECT_EQ(m.error().code, Errc::Corrupt);
  }
  close(fd);
}

// ---- provider on this machine ------------------------------------------------------------------------

TEST(LibcameraProvider, StartsListsAndNamesMissingCameras) {
  auto provider = LibcameraProvider::create();
  if (!provider.ok()) {
    // A container without the libcamera runtime pieces: the failure must say what did not start.
    EXPECT_EQ(provider.error().code, Errc::Io);
    EXPECT_NE(provider.error().message.find("CameraManager did not start"), std::string::npos)
        << provider.error().message;
    return;
  }
  auto cameras = provider.value()->list();
  ASSERT_TRUE(cameras.ok());
  auto opened = provider.value()->open("anything");
  ASSERT_FALSE(opened.ok());
  EXPECT_EQ(opened.error().code, Errc::NotFound);
  if (cameras->empty()) {
    EXPECT_NE(opened.error().message.find("no cameras found"), std::string::npos) << opened.error().message;
  } else {
    EXPECT_NE(opened.error().message.find(cameras->front().id), std::string::npos) << opened.error().message;
  }
}

TEST(LibcameraProvider, OnePerProcessAndReusableAfterwards) {
  {
    auto first = LibcameraProvider::create();
    if (!first.ok()) GTEST_SKIP() << "CameraManager cannot start here: " << first.error().message;
    auto second = LibcameraProvider::create();
    ASSERT_FALSE(second.ok());
    EXPECT_EQ(second.error().code, Errc::Busy);
    EXPECT_NE(second.error().message.find("allows one"), std::string::npos) << second.error().message;
  }
  auto again = LibcameraProvider::create();  // the first one is gone: a new manager may start
  EXPECT_TRUE(again.ok()) << again.error().what();
}

TEST(LibcameraProvider, RejectsBadOptionsBeforeStarting) {
  LibcameraProviderOptions bad;
  bad.locations = {{"i2c@1", "middle"}};
  auto p = LibcameraProvider::create(bad);
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.error().code, Errc::InvalidArgument);
  LibcameraProviderOptions zero;
  zero.frameQueueCapacity = 0;
  auto q = LibcameraProvider::create(zero);
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.error().code, Errc::InvalidArgument);
}

// ---- public headers stay libcamera-free ----------------------------------------------------------------

TEST(PublicHeaders, NeverIncludeLibcamera) {
  const fs::path dir = fs::path(FACEBOOTH_SOURCE_DIR) / "appliance/capture/libcamera/include";
  int headers = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.path().extension() != ".hpp") continue;
    ++headers;
    std::ifstream in(entry.path());
    std::string line;
    while (std::getline(in, line))
      EXPECT_EQ(line.find("#include <libcamera/"), std::string::npos) << entry.path() << ": " << line;
  }
  EXPECT_GE(headers, 6);
}
