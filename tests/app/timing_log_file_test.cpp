#include "app/timing_log_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/read_text.hpp"

namespace gazestab::app {
namespace {

namespace fs = std::filesystem;
using test::read_text;

struct TempDir {
  fs::path path;
  TempDir() {
    char pattern[] = "/tmp/gazestab-timing-log-XXXXXX";
    path = ::mkdtemp(pattern);
  }
  ~TempDir() { fs::remove_all(path); }
};

constexpr ClockAnchor kAnchor{1'797'911'756'693'873'253, 2'756'085'215'284};
const std::string kRow(100, 'x');

int rows_in(const fs::path& file) {
  int n = 0;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) n += line == kRow ? 1 : 0;
  return n;
}

TEST(TimingLogFile, TheHeaderAnchorsTheMonotonicTimesToTheWallClock) {
  EXPECT_EQ(anchor_line(kAnchor, "settings s.toml fnv1a64 00ff", 2),
            "# gazestab timing log: anchor realtime 2026-12-22T03:55:56.693873253Z (1797911756.693873253 s), "
            "monotonic 2756.085215284 s; settings s.toml fnv1a64 00ff; part 2\n");
}

TEST(TimingLogFile, AnExistingLogIsRotatedAwayNeverOverwritten) {
  TempDir dir;
  const fs::path file = dir.path / "timing.csv";
  const TimingLogSettings settings{file.string(), 0.0, 2};
  for (int run = 1; run <= 3; ++run) {
    TimingLogFile log(settings, kAnchor, "run " + std::to_string(run), "a,b\n");
    for (int i = 0; i < run; ++i) log.write(kRow + "\n");
  }
  EXPECT_EQ(rows_in(file), 3);
  EXPECT_EQ(rows_in(dir.path / "timing.csv.1"), 2);
  EXPECT_EQ(rows_in(dir.path / "timing.csv.2"), 1);
  EXPECT_NE(read_text(dir.path / "timing.csv.2").find("; run 1; part 1\na,b\n"), std::string::npos);
  // A fourth run drops the oldest (keep_files = 2) and keeps the rest.
  { TimingLogFile log(settings, kAnchor, "run 4", "a,b\n"); }
  EXPECT_EQ(rows_in(dir.path / "timing.csv.2"), 2);
  EXPECT_FALSE(fs::exists(dir.path / "timing.csv.3"));
}

TEST(TimingLogFile, PastTheSizeLimitANewPartBeginsWithItsOwnHeader) {
  TempDir dir;
  const fs::path file = dir.path / "timing.csv";
  TimingLogFile log(TimingLogSettings{file.string(), 0.001, 5}, kAnchor, "s", "a,b\n");  // 1000 bytes
  for (int i = 0; i < 25; ++i) log.write(kRow + "\n");
  log.flush();
  // A header of about 120 bytes, then 9 rows of 101 pass 1000 bytes: parts of 9, 9 and 7 rows.
  EXPECT_EQ(log.part(), 3);
  EXPECT_FALSE(fs::exists(dir.path / "timing.csv.3"));
  int rows = 0;
  for (const char* name : {"timing.csv", "timing.csv.1", "timing.csv.2"}) {
    const std::string text = read_text(dir.path / name);
    EXPECT_EQ(text.rfind("# gazestab timing log: anchor realtime", 0), 0u) << name;
    EXPECT_LE(text.size(), 1000u + 101u + 200u) << name << ": past the limit by more than a row";
    rows += rows_in(dir.path / name);
  }
  EXPECT_EQ(rows, 25) << "rows lost or doubled across the parts";
  EXPECT_EQ(log.write_errors(), 0u);
}

TEST(TimingLogFile, AMissingDirectoryIsRefusedWithTheReason) {
  try {
    TimingLogFile log(TimingLogSettings{"/nonexistent-gazestab/timing.csv", 0.0, 1}, kAnchor, "", "");
    ADD_FAILURE() << "opened";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "/nonexistent-gazestab/timing.csv: cannot open the timing log: No such file or directory");
  }
}

TEST(TimingLogFile, AFullDiskIsCountedAndSaidNotACrash) {
  TimingLogFile log(TimingLogSettings{"/dev/full", 0.0, 1}, kAnchor, "", "");
  for (int i = 0; i < 100; ++i) log.write(kRow + "\n");  // past stdio's buffer: fwrite sees ENOSPC
  log.flush();
  EXPECT_GE(log.write_errors(), 1u);
  EXPECT_TRUE(fs::exists("/dev/full")) << "a device was rotated away";
}

}  // namespace
}  // namespace gazestab::app
