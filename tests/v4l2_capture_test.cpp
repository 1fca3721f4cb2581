// The v4l2 frame source over V4l2Capture, on the kernel where it can run here (/dev/null is
// no V4L2 device) and on an emulated device behind the syscall seam elsewhere: format
// negotiation, the side-by-side split (GREY and YUYV, padded rows), kernel stamps, a poll that
// never waits, flagged and short buffers dropped and requeued, EIO counted, and a camera that
// goes away (ENODEV) closed, reported down and reopened when it is back.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "apace/rt/stereo_frame_source.hpp"
#include "support/emulated_v4l2_device.hpp"

namespace apace::rt {
namespace {

using test::EmulatedV4l2Device;
constexpr int kW = 64, kH = 48;  // one image; the device frame is 2 kW x kH
constexpr std::uint64_t kSecond = 1'000'000'000ull;

std::uint8_t left_px(int x, int y) { return static_cast<std::uint8_t>((3 * x + 5 * y) & 0xff); }
std::uint8_t right_px(int x, int y) { return static_cast<std::uint8_t>((7 * x + y + 100) & 0xff); }

// A side-by-side frame as the device lays it out (YUYV: Y0 U Y1 V, chroma 128).
EmulatedV4l2Device::Frame make_frame(const EmulatedV4l2Device& dev, bool yuyv, std::uint64_t stamp_ns) {
  EmulatedV4l2Device::Frame f;
  f.bytes.assign(dev.frame_bytes(), 0xee);  // padding bytes must never show in the images
  f.stamp_ns = stamp_ns;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < 2 * kW; ++x) {
      const std::uint8_t v = x < kW ? left_px(x, y) : right_px(x - kW, y);
      const std::size_t row = std::size_t{dev.bytes_per_line()} * y;
      if (yuyv) f.bytes[row + 2 * x] = v, f.bytes[row + 2 * x + 1] = 128;
      else f.bytes[row + x] = v;
    }
  return f;
}

void expect_pair(const StereoFrame& fr) {
  ASSERT_EQ(fr.left.cols, kW);
  ASSERT_EQ(fr.right.rows, kH);
  int wrong = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      wrong += (fr.left.at<std::uint8_t>(y, x) != left_px(x, y)) + (fr.right.at<std::uint8_t>(y, x) != right_px(x, y));
  EXPECT_EQ(wrong, 0);
}

TEST(V4l2Source, KernelSaysDevNullIsNoV4l2Device) {
  auto src = make_v4l2_source("/dev/null", kW, kH);
  ASSERT_FALSE(src);
  EXPECT_NE(src.error().message.find("v4l2: /dev/null: not a V4L2 device (VIDIOC_QUERYCAP: "), std::string::npos)
      << src.error().message;
}

TEST(V4l2Source, GreyPairIsSplitAndCarriesTheKernelStamp) {
  EmulatedV4l2Device dev(2 * kW, kH, V4L2_PIX_FMT_GREY);
  auto src = make_v4l2_source("/dev/video-emulated", kW, kH, dev);
  ASSERT_TRUE(src) << src.error().message;
  EXPECT_EQ(dev.mapped(), 4);
  StereoFrame fr;
  auto none = (*src)->next(0, fr);
  ASSERT_TRUE(none);
  EXPECT_FALSE(*none);  // nothing captured yet: no frame, and no wait
  dev.push(make_frame(dev, false, 12 * kSecond + 500'000'000ull));
  auto got = (*src)->next(0, fr);
  ASSERT_TRUE(got && *got);
  expect_pair(fr);
  EXPECT_EQ(fr.stamp_ns, 12 * kSecond + 500'000'000ull);
  EXPECT_EQ(dev.max_poll_timeout_ms(), 0);
  src->reset();
  EXPECT_EQ(dev.mapped(), 0);
  EXPECT_EQ(dev.open_descriptors(), 0);
}

TEST(V4l2Source, YuyvWithPaddedRowsKeepsTheLumaOnly) {
  EmulatedV4l2Device dev(2 * kW, kH, V4L2_PIX_FMT_YUYV, /*row_padding=*/32);
  auto src = make_v4l2_source("/dev/video-emulated", kW, kH, dev);
  ASSERT_TRUE(src) << src.error().message;
  for (int i = 0; i < 6; ++i) dev.push(make_frame(dev, true, (i + 1) * kSecond));  // more than the 4 buffers
  StereoFrame fr;
  for (int i = 0; i < 6; ++i) {
    auto got = (*src)->next(0, fr);
    ASSERT_TRUE(got && *got) << "frame " << i << ": a buffer was not given back";
    expect_pair(fr);
    EXPECT_EQ(fr.stamp_ns, (i + 1) * kSecond);
  }
}

TEST(V4l2Source, RefusesFormatsAndSizesItCannotRead) {
  EmulatedV4l2Device mjpeg(2 * kW, kH, V4L2_PIX_FMT_MJPEG);
  auto a = make_v4l2_source("/dev/video-emulated", kW, kH, mjpeg);
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find("offers pixel format 'MJPG', apace-vio reads GREY or YUYV"), std::string::npos)
      << a.error().message;
  EXPECT_EQ(mjpeg.open_descriptors(), 0);
  EmulatedV4l2Device wide(1280, 720, V4L2_PIX_FMT_GREY);
  auto b = make_v4l2_source("/dev/video-emulated", kW, kH, wide);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("frame is 1280x720, expected a side-by-side pair of 128x48"), std::string::npos)
      << b.error().message;
  EXPECT_FALSE(make_v4l2_source("/dev/video-emulated", kW, kH, wide, 0.0));
}

TEST(V4l2Source, FlaggedShortAndFailedReadsAreDroppedAndCounted) {
  EmulatedV4l2Device dev(2 * kW, kH, V4L2_PIX_FMT_GREY);
  auto src = make_v4l2_source("/dev/video-emulated", kW, kH, dev);
  ASSERT_TRUE(src) << src.error().message;
  for (int i = 0; i < 3; ++i) {  // six bad buffers: more than the four the driver has
    auto flagged = make_frame(dev, false, kSecond);
    flagged.flags |= V4L2_BUF_FLAG_ERROR;
    dev.push(flagged);
    auto short_frame = make_frame(dev, false, kSecond);
    short_frame.bytesused = 100;
    dev.push(short_frame);
  }
  auto eio = make_frame(dev, false, 2 * kSecond);
  eio.dqbuf_errno = EIO;
  dev.push(eio);
  StereoFrame fr;
  int frames = 0;
  for (int i = 0; i < 8; ++i) {
    auto r = (*src)->next(0, fr);
    ASSERT_TRUE(r);
    frames += *r;
  }
  EXPECT_EQ(frames, 1);
  expect_pair(fr);
  EXPECT_EQ(fr.stamp_ns, 2 * kSecond);
  EXPECT_EQ((*src)->rejected(), 6u);
  EXPECT_EQ((*src)->device_counters().read_errors, 1u);
  EXPECT_FALSE((*src)->device_lost());
}

TEST(V4l2Source, AGoneCameraIsClosedReportedAndReopened) {
  EmulatedV4l2Device dev(2 * kW, kH, V4L2_PIX_FMT_GREY);
  auto src = make_v4l2_source("/dev/video-emulated", kW, kH, dev, 0.5);
  ASSERT_TRUE(src) << src.error().message;
  StereoFrameSource& s = **src;
  StereoFrame fr;
  dev.push(make_frame(dev, false, kSecond));
  ASSERT_TRUE(*s.next(10 * kSecond, fr));
  dev.unplug();
  auto r = s.next(10 * kSecond, fr);
  ASSERT_TRUE(r) << "a lost camera is not a final error";
  EXPECT_FALSE(*r);
  EXPECT_TRUE(s.device_lost());
  EXPECT_EQ(s.device_counters().device_losses, 1u);
  EXPECT_EQ(dev.open_descriptors(), 0);
  EXPECT_EQ(dev.mapped(), 0);
  // Not before the reopen period; then tried each period while the device is still absent.
  EXPECT_FALSE(*s.next(10 * kSecond + 400'000'000ull, fr));
  EXPECT_EQ(dev.opens(), 1);
  EXPECT_FALSE(*s.next(10 * kSecond + 600'000'000ull, fr));
  EXPECT_TRUE(s.device_lost());
  dev.plug();
  dev.push(make_frame(dev, false, 11 * kSecond));
  EXPECT_FALSE(*s.next(10 * kSecond + 800'000'000ull, fr)) << "tried again within the period";
  EXPECT_EQ(dev.opens(), 1);
  auto back = s.next(11 * kSecond + 200'000'000ull, fr);
  ASSERT_TRUE(back);
  EXPECT_TRUE(*back);
  EXPECT_FALSE(s.device_lost());
  EXPECT_EQ(dev.opens(), 2);
  EXPECT_EQ(s.device_counters().reopens, 1u);
  expect_pair(fr);
  EXPECT_EQ(fr.stamp_ns, 11 * kSecond);
}

}  // namespace
}  // namespace apace::rt
