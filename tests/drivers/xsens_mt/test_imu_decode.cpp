// gazestab-imu decode on a corrupted capture prints exactly the intact samples on stdout, and
// its counters on stderr.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "corrupt_stream.hpp"
#include "common/child_process.hpp"
#include "common/read_text.hpp"

namespace gazestab::xsens {
namespace {

std::string write_capture(const std::vector<std::uint8_t>& bytes, int seed) {
  const std::string path =
      std::string(GAZESTAB_BINARY_DIR) + "/xsens_capture_" + std::to_string(seed) + ".bin";
  std::FILE* file = std::fopen(path.c_str(), "wb");
  EXPECT_NE(file, nullptr);
  std::fwrite(bytes.data(), 1, bytes.size(), file);
  std::fclose(file);
  return path;
}

// `"counter":N` of a sample line; -1 for other lines.
long counter_of(const std::string& line) {
  const std::string key = "{\"counter\":";
  return line.rfind(key, 0) == 0 ? std::stol(line.substr(key.size())) : -1;
}

TEST(XsensImuDecode, CorruptedCaptureGivesExactlyItsIntactSamples) {
  for (int seed = 1; seed <= 5; ++seed) {
    std::mt19937 rng(static_cast<std::mt19937::result_type>(seed));
    const test::Corrupted corrupted = test::corrupted_stream(rng, 300);
    const std::string path = write_capture(corrupted.stream, seed);
    const std::string err = path + ".err";
    gazestab::test::ChildProcess imu({GAZESTAB_IMU, "decode", path}, {"", err, true, true});
    ASSERT_TRUE(imu.started());
    std::vector<std::uint16_t> counters;
    std::string line;
    while (imu.read_line(line, 10'000)) {
      const long counter = counter_of(line);
      ASSERT_GE(counter, 0) << "not a sample on stdout: " << line;
      counters.push_back(static_cast<std::uint16_t>(counter));
      EXPECT_NE(line.find("\"gyr\":["), std::string::npos);
    }
    EXPECT_EQ(imu.wait(), 0);
    EXPECT_EQ(counters, corrupted.intact) << "seed " << seed;
    const std::string stats = gazestab::test::read_text(err);
    EXPECT_EQ(stats.rfind("{\"frames\":", 0), 0U) << stats;
    EXPECT_NE(stats.find("\"samples\":" + std::to_string(corrupted.intact.size()) + ","), std::string::npos)
        << stats;
    std::remove(path.c_str());
    std::remove(err.c_str());
  }
}

TEST(XsensImuDecode, GoldenExampleDecodesToItsJson) {
  const auto frame = test::hex(
      "FA FF 32 26 00000000 00000000 411CF5C3 3C23D70A BCA3D70A 3F000000 3E99999A 3DCCCCCD "
      "BF4CCCCD 04D2 AF");
  const std::string path = write_capture(frame, 0);
  const std::string err = path + ".err";
  gazestab::test::ChildProcess imu({GAZESTAB_IMU, "decode", path}, {"", err, true, true});
  std::string line;
  ASSERT_TRUE(imu.read_line(line, 10'000));
  EXPECT_EQ(line,
            "{\"counter\":1234,\"acc\":[0,0,9.81],\"gyr\":[0.01,-0.02,0.5],\"mag\":[0.3,0.1,-0.8]}");
  EXPECT_FALSE(imu.read_line(line, 10'000)) << line;
  EXPECT_EQ(imu.wait(), 0);
  const std::string stats = gazestab::test::read_text(err);
  EXPECT_EQ(stats.rfind("{\"frames\":1,\"bad_checksum\":0,\"skipped_bytes\":0,", 0), 0U) << stats;
  std::remove(path.c_str());
  std::remove(err.c_str());
}

}  // namespace
}  // namespace gazestab::xsens
