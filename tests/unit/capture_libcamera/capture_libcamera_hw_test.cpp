// Hardware test: opens every camera libcamera sees, configures it, grabs frames. Exits 77 (CTest: skipped)
// when the CameraManager cannot start or sees no camera.
#include "facebooth/capture/libcamera/provider.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <ctime>

using namespace facebooth;
using namespace facebooth::capture;

namespace {

LibcameraProvider* gProvider = nullptr;  // one per process (libcamera's rule), owned by main()
std::vector<CameraInfo> gCameras;

std::int64_t monotonicNowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

TEST(LibcameraHardware, EveryCameraDeliversFreeRunningFrames) {
  for (const CameraInfo& info : gCameras) {
    SCOPED_TRACE("camera " + info.id + " (" + info.model + ")");
    auto opened = gProvider->open(info.id);
    ASSERT_TRUE(opened.ok()) << opened.error().what();
    Camera& cam = *opened.value();
    EXPECT_EQ(cam.info().id, info.id);

    StreamConfig cfg;  // the booth's 1456x1088
    cfg.externalTrigger = false;
    cfg.bufferCount = 4;
    Status st = cam.configure(cfg);
    std::string monoError;
    if (!st.ok() && st.error().code == Errc::Unsupported) {
      monoError = st.error().message;
      if (monoError.find("trigger") != std::string::npos) {
        std::printf("skipping %s: %s\n", info.id.c_str(), monoError.c_str());
        continue;  // armed for external trigger: without pulses no frame can come
      }
      cfg.format = PixelFormat::Rgb8;
      st = cam.configure(cfg);
    }
    if (!st.ok() && st.error().code == Errc::Unsupported) {
      std::printf("skipping %s: neither mono nor RGB at 1456x1088: %s / %s\n", info.id.c_str(), monoError.c_str(),
                  st.error().message.c_str());
      continue;
    }
    ASSERT_TRUE(st.ok()) << st.error().what();

    ASSERT_TRUE(cam.start().ok());
    auto first = cam.waitFrame(std::chrono::seconds(5));
    ASSERT_TRUE(first.ok()) << first.error().what();
    auto second = cam.waitFrame(std::chrono::seconds(5));
    ASSERT_TRUE(second.ok()) << second.error().what();
    EXPECT_EQ(first->image.cols, cfg.width);
    EXPECT_EQ(first->image.rows, cfg.height);
    EXPECT_EQ(first->image.type(), cfg.format == PixelFormat::Rgb8 ? CV_8UC3 : CV_8UC1);
    EXPECT_GT(second->sequence, first->sequence);
    EXPECT_GT(second->timestampNs, first->timestampNs);
    EXPECT_LE(second->timestampNs, monotonicNowNs());  // converted to CLOCK_MONOTONIC: never in the future
    EXPECT_TRUE(cam.stop().ok());
    EXPECT_TRUE(cam.stop().ok());  // twice is fine
    auto after = cam.waitFrame(std::chrono::milliseconds(10));
    ASSERT_FALSE(after.ok());
    EXPECT_EQ(after.error().code, Errc::InvalidArgument);
  }
}

TEST(LibcameraHardware, SecondOpenOfACameraIsBusy) {
  auto a = gProvider->open(gCameras.front().id);
  ASSERT_TRUE(a.ok()) << a.error().what();
  auto b = gProvider->open(gCameras.front().id);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.error().code, Errc::Busy);
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  auto provider = LibcameraProvider::create();
  if (!provider.ok()) {
    std::printf("skipped: %s\n", provider.error().what().c_str());
    return 77;
  }
  auto cameras = provider.value()->list();
  if (!cameras.ok() || cameras->empty()) {
    std::printf("skipped: libcamera sees no camera on this machine\n");
    return 77;
  }
  gProvider = provider.value().get();
  gCameras = cameras.value();
  return RUN_ALL_TESTS();
}
