// The streaming parser against damaged streams: every intact frame is recovered exactly once,
// whatever the corruption and the chunking, and each failure kind is counted.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "corrupt_stream.hpp"
#include "test_helpers.hpp"
#include "xsens_mt/mt_data.hpp"
#include "xsens_mt/mt_frame.hpp"
#include "xsens_mt/mt_parser.hpp"

namespace gazestab::xsens {
namespace {

using namespace test;

bool same_sample(const MtSample& a, const MtSample& b) {
  return a.acc == b.acc && a.gyr == b.gyr && a.mag == b.mag && a.counter == b.counter;
}

struct Parsed {
  std::vector<std::uint16_t> counters;  ///< samples byte-identical to a generated frame
  std::size_t bogus = 0;  ///< damaged frames completed by garbage into a valid checksum
  std::size_t emitted_bytes = 0;
  MtParserStats parser;
  MtDataStats data;
};

// Feeds `stream` in random chunks of 1..max_chunk bytes, draining after every chunk.
Parsed parse_in_chunks(std::span<const std::uint8_t> stream, std::mt19937& rng,
                       std::size_t max_chunk) {
  MtParser parser;
  MtDataDecoder decoder(CALIB_COUNTER);
  Parsed parsed;
  const auto drain = [&] {
    MtMessage message;
    MtSample sample;
    while (parser.next(message)) {
      parsed.emitted_bytes += frame_size(message.data.size());
      if (decoder.decode(message, sample) != MtDataDecoder::Result::sample) continue;
      if (same_sample(sample, sample_for(sample.counter))) {
        parsed.counters.push_back(sample.counter);
      } else {
        ++parsed.bogus;
      }
    }
  };
  std::uniform_int_distribution<std::size_t> chunk(1, max_chunk);
  for (std::size_t pos = 0; pos < stream.size();) {
    const std::size_t n = std::min(chunk(rng), stream.size() - pos);
    EXPECT_EQ(parser.feed(stream.subspan(pos, n)), n);
    pos += n;
    drain();
  }
  parser.end_of_input();
  drain();
  parsed.parser = parser.stats();
  parsed.data = decoder.stats();
  return parsed;
}

std::uint64_t gaps_in(const std::vector<std::uint16_t>& counters) {
  std::uint64_t gaps = 0;
  for (std::size_t i = 1; i < counters.size(); ++i) {
    if (counters[i] != static_cast<std::uint16_t>(counters[i - 1] + 1U)) ++gaps;
  }
  return gaps;
}

std::string difference(const std::vector<std::uint16_t>& want, const std::vector<std::uint16_t>& got) {
  std::multiset<std::uint16_t> missing(want.begin(), want.end());
  std::ostringstream extra;
  for (const std::uint16_t counter : got) {
    const auto it = missing.find(counter);
    if (it == missing.end()) {
      extra << ' ' << counter;
    } else {
      missing.erase(it);
    }
  }
  std::ostringstream text;
  text << "missing";
  for (const std::uint16_t counter : missing) text << ' ' << counter;
  text << ", extra" << extra.str();
  return text.str();
}

TEST(XsensMtParserCorruption, RecoversEveryIntactFrameExactlyOnce) {
  constexpr int STREAMS = 300;
  std::size_t intact_total = 0;
  std::size_t recovered_total = 0;
  std::uint64_t bad_checksums = 0;
  std::uint64_t collisions = 0;
  std::size_t bogus_total = 0;
  std::size_t bytes_total = 0;
  for (int seed = 1; seed <= STREAMS; ++seed) {
    std::mt19937 rng(static_cast<std::mt19937::result_type>(seed));
    const Corrupted corrupted = corrupted_stream(rng, 200);
    const Parsed parsed = parse_in_chunks(corrupted.stream, rng, 1 + static_cast<std::size_t>(seed % 97));
    ASSERT_EQ(parsed.counters, corrupted.intact)
        << "seed " << seed << ": " << difference(corrupted.intact, parsed.counters);
    EXPECT_EQ(parsed.parser.skipped_bytes + parsed.emitted_bytes, corrupted.stream.size());
    if (parsed.bogus == 0) {
      EXPECT_EQ(parsed.data.counter_gaps, gaps_in(corrupted.intact));
    }
    EXPECT_EQ(parsed.parser.refused_bytes, 0U);
    intact_total += corrupted.intact.size();
    recovered_total += parsed.counters.size();
    bad_checksums += parsed.parser.bad_checksum;
    collisions += parsed.parser.overlapped;
    bogus_total += parsed.bogus;
    bytes_total += corrupted.stream.size();
  }
  // An 8-bit checksum passes 1 in 256 random candidates; only those completed by garbage (not
  // by a following frame, which the parser detects) can get through. Far below 1 in 1000 frames.
  EXPECT_LT(bogus_total * 1000, intact_total);
  std::printf("streams %d (%zu bytes): intact %zu recovered %zu, bogus %zu, bad checksums %llu, "
              "collisions detected %llu\n",
              STREAMS, bytes_total, intact_total, recovered_total, bogus_total,
              static_cast<unsigned long long>(bad_checksums),
              static_cast<unsigned long long>(collisions));
}

TEST(XsensMtParserCorruption, BadFrameCostsOnlyItsBytes) {
  auto bad = mtdata_frame(1);
  bad[10] ^= 0x01;
  const auto good = mtdata_frame(2);
  std::vector<std::uint8_t> stream = bad;
  append(stream, good);
  MtParser parser;
  parser.feed(stream);
  std::vector<test::OwnedMessage> messages;
  test::drain(parser, messages);
  ASSERT_EQ(messages.size(), 1U);
  EXPECT_EQ(parser.stats().bad_checksum, 1U);
  EXPECT_EQ(parser.stats().skipped_bytes, bad.size());
}

TEST(XsensMtParserCorruption, TruncatedFrameDoesNotHideTheNextOne) {
  // The truncated frame claims 38 bytes, which swallow the start of the next frame.
  auto truncated = mtdata_frame(1);
  truncated.resize(20);
  std::vector<std::uint8_t> stream = truncated;
  append(stream, mtdata_frame(2));
  append(stream, mtdata_frame(3));
  MtParser parser;
  parser.feed(stream);
  std::vector<test::OwnedMessage> messages;
  test::drain(parser, messages);
  ASSERT_EQ(messages.size(), 2U);
  EXPECT_EQ(parser.stats().skipped_bytes, 20U);
  EXPECT_EQ(parser.stats().frames, 2U);
}

TEST(XsensMtParserCorruption, OversizeLengthIsCountedAndSkipped) {
  MtParser parser(MAXSHORTDATALEN);
  auto stream = test::hex("FA FF 32 FF 01 00 11 22");  // extended length 256 > 254
  append(stream, mtdata_frame(7));
  parser.feed(stream);
  std::vector<test::OwnedMessage> messages;
  test::drain(parser, messages);
  ASSERT_EQ(messages.size(), 1U);
  EXPECT_EQ(parser.stats().oversize, 1U);
  EXPECT_EQ(parser.stats().skipped_bytes, 8U);
}

TEST(XsensMtParserCorruption, GarbageBetweenFramesIsSkippedByteExact) {
  std::vector<std::uint8_t> stream = test::hex("00 11 FA 22 33");
  append(stream, mtdata_frame(1));
  append(stream, test::hex("44 55"));
  append(stream, mtdata_frame(2));
  MtParser parser;
  parser.feed(stream);
  std::vector<test::OwnedMessage> messages;
  test::drain(parser, messages);
  parser.end_of_input();
  test::drain(parser, messages);
  EXPECT_EQ(messages.size(), 2U);
  EXPECT_EQ(parser.stats().skipped_bytes, 7U);
}

TEST(XsensMtParserCorruption, EndOfInputResynchronisesThroughAnIncompleteCandidate) {
  // A stray preamble claiming 200 bytes hides a complete frame; only end of input resolves it.
  std::vector<std::uint8_t> stream = test::hex("FA FF 32 C8");
  append(stream, mtdata_frame(9));
  MtParser parser;
  parser.feed(stream);
  std::vector<test::OwnedMessage> messages;
  test::drain(parser, messages);
  EXPECT_TRUE(messages.empty());
  parser.end_of_input();
  test::drain(parser, messages);
  EXPECT_EQ(messages.size(), 1U);
  EXPECT_EQ(parser.stats().truncated, 1U);
}

TEST(XsensMtParserStreaming, FeedRefusesWhatDoesNotFitAndCountsIt) {
  MtParser parser;
  std::vector<std::uint8_t> zeros(MtParser::kBufferSize + 10, 0x00);
  EXPECT_EQ(parser.feed(zeros), MtParser::kBufferSize);
  EXPECT_EQ(parser.stats().refused_bytes, 10U);
  MtMessage message;
  EXPECT_FALSE(parser.next(message));
  EXPECT_EQ(parser.stats().skipped_bytes, MtParser::kBufferSize);
}

TEST(XsensMtParserStreaming, ByteByByteFeedEmitsEachFrameOnItsLastByte) {
  const auto frame = mtdata_frame(5);
  MtParser parser;
  MtMessage message;
  for (int round = 0; round < 3; ++round) {
    for (std::size_t i = 0; i < frame.size(); ++i) {
      parser.feed(std::span(frame).subspan(i, 1));
      EXPECT_EQ(parser.next(message), i + 1 == frame.size()) << i;
    }
  }
  EXPECT_EQ(parser.stats().frames, 3U);
}

}  // namespace
}  // namespace gazestab::xsens
