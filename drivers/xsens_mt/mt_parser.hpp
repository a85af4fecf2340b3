// Streaming parser for the Xsens MT protocol: fed arbitrary chunks of received bytes, it emits
// whole, checksum-verified messages. Real-time safe: fixed internal buffer, no allocation, no I/O.
//
// Resynchronisation follows Xsens' own CMTComm::readMessageRaw / Cmt2s::readMessage: a candidate
// frame whose checksum fails (or whose length is implausible) costs only its preamble byte; the
// search for the next 0xFA restarts *inside* the bad frame, so a frame hidden under a bogus
// claimed length is never lost. On top of that, the 8-bit checksum accepts one random candidate
// in 256: a validated candidate that is not followed by the next frame header but overlaps
// another valid frame is treated as such a collision (counted in `overlapped`) and skipped.
// What the checksum cannot catch is a damaged frame completed by garbage into a valid one; such a
// message reaches the caller (an MTData one usually shows up as a length or counter anomaly).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "xsens_mt/mt_frame.hpp"
#include "xsens_mt/mt_protocol.hpp"

namespace gazestab::xsens {

/// A counter per failure kind. Bytes are skipped_bytes iff they belong to no emitted frame.
struct MtParserStats {
  std::uint64_t frames = 0;          ///< valid frames emitted
  std::uint64_t bad_checksum = 0;    ///< candidates whose checksum failed
  std::uint64_t oversize = 0;        ///< candidates claiming more than the maximum payload
  std::uint64_t overlapped = 0;      ///< checksum collisions overlapping a later valid frame
  std::uint64_t truncated = 0;       ///< candidates cut short by end_of_input()
  std::uint64_t skipped_bytes = 0;   ///< bytes outside every emitted frame
  std::uint64_t refused_bytes = 0;   ///< bytes feed() could not take (caller did not drain)
};

class MtParser {
 public:
  /// Holds the longest frame plus one more, so an overlap decision never runs out of room.
  static constexpr std::size_t kBufferSize = 2 * MAXMSGLEN;

  /// `max_payload` bounds the LEN the parser believes (MAXDATALEN; an MTx never sends more
  /// than MAXSHORTDATALEN, and a smaller bound shortens the stall behind a bogus length).
  explicit MtParser(std::size_t max_payload = MAXDATALEN);

  /// Appends received bytes; returns how many were taken (all of them whenever next() has been
  /// drained since the last feed). Invalidates earlier MtMessage::data spans.
  std::size_t feed(std::span<const std::uint8_t> bytes);
  /// Feeds all of `bytes`, calling on_message(const MtMessage&) for each message as it
  /// completes, draining between partial feeds so nothing is refused. Real-time safe when
  /// on_message is. (Progress is guaranteed: a drained parser never holds more than
  /// kBufferSize - 1 bytes.)
  template <typename OnMessage>
  void feed_all(std::span<const std::uint8_t> bytes, OnMessage&& on_message) {
    MtMessage message;
    do {
      bytes = bytes.subspan(feed(bytes));
      while (next(message)) on_message(message);
    } while (!bytes.empty());
  }
  /// Pops the next complete valid message (its data points into the parser buffer, valid until
  /// the next feed()); false when more bytes are needed.
  bool next(MtMessage& message);
  /// Declares that no more bytes will come (end of a capture file): incomplete candidates are
  /// then resynchronised through instead of waited for.
  void end_of_input() { end_of_input_ = true; }
  void reset();

  const MtParserStats& stats() const { return stats_; }

 private:
  enum class Candidate { incomplete, oversize, bad_checksum, valid };
  enum class Verdict { accept, wait, collision };

  Candidate examine(std::size_t pos, std::size_t& total) const;
  bool starts_frame(std::size_t pos, std::uint8_t bid) const;
  Verdict judge(std::size_t pos, std::size_t total) const;
  /// The first PREAMBLE in [from, to), or `to`.
  std::size_t find_preamble(std::size_t from, std::size_t to) const;
  bool reject_candidate(Candidate candidate);
  void seek_preamble();
  void skip(std::size_t count);
  void compact();

  std::array<std::uint8_t, kBufferSize> buffer_{};
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  std::size_t max_payload_;
  bool end_of_input_ = false;
  MtParserStats stats_{};
};

}  // namespace gazestab::xsens
