// IIO scan layout: `_type` strings, index ordering, alignment and padding, decoding.

#include "geoposed/drivers/iio_scan.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace geoposed::drivers {
namespace {

TEST(IioScanType, ParsesTheAbiForms) {
  auto t = parse_iio_scan_type("le:s16/16>>0");
  ASSERT_TRUE(t);
  EXPECT_FALSE(t->big_endian);
  EXPECT_EQ(t->format, 's');
  EXPECT_EQ(t->bits, 16u);
  EXPECT_EQ(t->storage_bits, 16u);
  EXPECT_EQ(t->shift, 0u);
  t = parse_iio_scan_type("be:u12/16>>4\n");  // sysfs adds a newline
  ASSERT_TRUE(t);
  EXPECT_TRUE(t->big_endian);
  EXPECT_EQ(t->format, 'u');
  EXPECT_EQ(t->bits, 12u);
  EXPECT_EQ(t->shift, 4u);
  t = parse_iio_scan_type("le:s64/64>>0");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->storage_bytes(), 8u);
  t = parse_iio_scan_type("le:f32/32");  // no shift given
  ASSERT_TRUE(t);
  EXPECT_EQ(t->format, 'f');
  t = parse_iio_scan_type("le:s20/32>>4");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->storage_bytes(), 4u);
}

TEST(IioScanType, RejectsMalformedStringsWithAReason) {
  for (const char* bad :
       {"", "xx:s16/16>>0", "le:q16/16>>0", "le:s16", "le:s16/", "le:s16/24>>0", "le:s17/16>>0",
        "le:s12/16>>8", "le:s16/16X3>>0", "le:s16/16>>", "le:s16/16>>0junk", "le:s0/16",
        "le:f16/16", "le:f32/32>>1", "le:s99999999999999999999/16", "\x01\x02\xff"}) {
    std::string why;
    EXPECT_FALSE(parse_iio_scan_type(bad, &why)) << bad;
    EXPECT_FALSE(why.empty()) << bad;
  }
}

IioChannel ch(const char* name, int index, const char* type) {
  IioChannel c;
  c.name = name;
  c.index = index;
  c.type = *parse_iio_scan_type(type);
  return c;
}

TEST(IioScanLayout, IndexOrderAlignmentAndPadding) {
  // Given out of order: sorted by index; the s64 timestamp aligned to 8; 3 x s16 = 6
  // bytes, padded to 8, + 8 = 16.
  std::vector<IioChannel> c = {ch("timestamp", 3, "le:s64/64>>0"), ch("accel_z", 2, "le:s16/16>>0"),
                               ch("accel_x", 0, "le:s16/16>>0"), ch("accel_y", 1, "le:s16/16>>0")};
  EXPECT_EQ(layout_scan(c), 16u);
  EXPECT_EQ(c[0].name, "accel_x");
  EXPECT_EQ(c[0].byte_offset, 0u);
  EXPECT_EQ(c[2].name, "accel_z");
  EXPECT_EQ(c[2].byte_offset, 4u);
  EXPECT_EQ(c[3].name, "timestamp");
  EXPECT_EQ(c[3].byte_offset, 8u);
  // u8, s32, s16: 0, 4 (aligned), 8; 10 bytes padded to the largest (4): 12.
  std::vector<IioChannel> m = {ch("a", 0, "le:u8/8>>0"), ch("b", 1, "le:s32/32>>0"),
                               ch("c", 2, "le:s16/16>>0")};
  EXPECT_EQ(layout_scan(m), 12u);
  EXPECT_EQ(m[1].byte_offset, 4u);
  EXPECT_EQ(m[2].byte_offset, 8u);
  // Six s16 and a timestamp: 12 bytes, the timestamp at 16, 24 in all.
  std::vector<IioChannel> imu;
  for (int i = 0; i < 6; ++i) imu.push_back(ch("x", i, "le:s16/16>>0"));
  imu.push_back(ch("timestamp", 6, "le:s64/64>>0"));
  EXPECT_EQ(layout_scan(imu), 24u);
  EXPECT_EQ(imu[6].byte_offset, 16u);
  std::vector<IioChannel> none;
  EXPECT_EQ(layout_scan(none), 0u);
}

TEST(IioScanDecode, SignShiftMaskEndianAndScale) {
  std::uint8_t rec[16] = {};
  // be:s12/16>>4: 0xFFF0 is -1; low 4 bits are other data (set, must be masked off).
  IioChannel a = ch("a", 0, "be:s12/16>>4");
  rec[0] = 0xFF, rec[1] = 0xF7;
  EXPECT_EQ(iio_raw_int(rec, a), -1);
  // le:u12/16>>4 of 0xABCD -> 0xABC.
  IioChannel b = ch("b", 0, "le:u12/16>>4");
  rec[0] = 0xCD, rec[1] = 0xAB;
  EXPECT_EQ(iio_raw_int(rec, b), 0xABC);
  // le:s16 0x8000 is -32768; scale and offset: (raw + offset) * scale.
  IioChannel c = ch("c", 0, "le:s16/16>>0");
  rec[0] = 0x00, rec[1] = 0x80;
  EXPECT_EQ(iio_raw_int(rec, c), -32768);
  c.scale = 0.5;
  c.offset = 8;
  EXPECT_DOUBLE_EQ(iio_value(rec, c), (-32768 + 8) * 0.5);
  // A 64-bit timestamp at its offset.
  IioChannel t = ch("timestamp", 1, "le:s64/64>>0");
  t.byte_offset = 8;
  const std::int64_t ts = 1'234'567'890'123'456'789;
  for (int i = 0; i < 8; ++i) rec[8 + i] = static_cast<std::uint8_t>(ts >> (8 * i));
  EXPECT_EQ(iio_raw_int(rec, t), ts);
  // be:s24/32>>0 of 0x00FFFFFE -> -2 (sign from bit 23).
  IioChannel d = ch("d", 0, "be:s24/32>>0");
  rec[0] = 0x00, rec[1] = 0xFF, rec[2] = 0xFF, rec[3] = 0xFE;
  EXPECT_EQ(iio_raw_int(rec, d), -2);
  // le:f32.
  IioChannel f = ch("f", 0, "le:f32/32");
  const float x = -3.25f;
  std::memcpy(rec, &x, 4);  // the test machine is little-endian, as the ABI here says
  EXPECT_EQ(iio_raw_value(rec, f), -3.25);
}

}  // namespace
}  // namespace geoposed::drivers
