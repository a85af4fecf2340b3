#include "xsens_mt/mt_parser.hpp"

#include <algorithm>
#include <cstring>

#include "xsens_mt/mt_frame.hpp"

namespace gazestab::xsens {

namespace {
constexpr std::size_t IND_LEN = 3;
constexpr std::size_t IND_LENEXTH = 4;
}  // namespace

MtParser::MtParser(std::size_t max_payload) : max_payload_(std::min(max_payload, MAXDATALEN)) {}

void MtParser::reset() {
  begin_ = end_ = 0;
  end_of_input_ = false;
  stats_ = {};
}

void MtParser::compact() {
  if (begin_ == 0) return;
  std::copy(buffer_.begin() + static_cast<std::ptrdiff_t>(begin_),
            buffer_.begin() + static_cast<std::ptrdiff_t>(end_), buffer_.begin());
  end_ -= begin_;
  begin_ = 0;
}

std::size_t MtParser::feed(std::span<const std::uint8_t> bytes) {
  if (end_ + bytes.size() > buffer_.size()) compact();
  const std::size_t taken = std::min(bytes.size(), buffer_.size() - end_);
  std::copy_n(bytes.begin(), taken, buffer_.begin() + static_cast<std::ptrdiff_t>(end_));
  end_ += taken;
  stats_.refused_bytes += bytes.size() - taken;
  return taken;
}

void MtParser::skip(std::size_t count) {
  begin_ += count;
  stats_.skipped_bytes += count;
}

// memchr, not std::find: libc's scans a word at a time, and the bytes are mostly payload.
std::size_t MtParser::find_preamble(std::size_t from, std::size_t to) const {
  const auto* first = buffer_.data() + from;
  const void* found = std::memchr(first, PREAMBLE, to - from);
  return found == nullptr ? to : from + static_cast<std::size_t>(static_cast<const std::uint8_t*>(found) - first);
}

void MtParser::seek_preamble() { skip(find_preamble(begin_, end_) - begin_); }

MtParser::Candidate MtParser::examine(std::size_t pos, std::size_t& total) const {
  const std::size_t available = end_ - pos;
  if (available < LEN_MSGHEADER) return Candidate::incomplete;
  std::size_t length = buffer_[pos + IND_LEN];
  std::size_t header = LEN_MSGHEADER;
  if (length == EXTLENCODE) {
    if (available < LEN_MSGEXTHEADER) return Candidate::incomplete;
    length = get_u16_be(std::span(buffer_).subspan(pos + IND_LENEXTH).first<2>());
    header = LEN_MSGEXTHEADER;
  }
  if (length > max_payload_) return Candidate::oversize;
  total = header + length + 1;
  if (available < total) return Candidate::incomplete;
  return checksum_valid(std::span(buffer_).subspan(pos + 1, total - 1)) ? Candidate::valid
                                                                        : Candidate::bad_checksum;
}

// A candidate may start a real frame (PRE then this BID or BID_MASTER).
bool MtParser::starts_frame(std::size_t pos, std::uint8_t bid) const {
  return pos + 1 < end_ && buffer_[pos] == PREAMBLE &&
         (buffer_[pos + 1] == bid || buffer_[pos + 1] == BID_MASTER);
}

// A valid frame starting inside this one means this one is a checksum collision, e.g. a truncated
// frame completed by the start of the next one. If an inner candidate is still incomplete, wait
// until it is decidable, unless the next frame header already follows (as in a clean stream).
// A clean stream thus waits only when a payload ending the buffered bytes holds FA FF
// (sample counter 0xFAFF: once per 65536 samples).
MtParser::Verdict MtParser::judge(std::size_t pos, std::size_t total) const {
  const std::uint8_t bid = buffer_[pos + 1];
  const std::size_t after = pos + total;
  const bool header_follows = starts_frame(after, bid);
  Verdict verdict = Verdict::accept;
  // Only a preamble can start a frame: jump to the next one.
  for (std::size_t inner = pos + 1; inner < after; ++inner) {
    inner = find_preamble(inner, after);
    if (inner == after || !starts_frame(inner, bid)) continue;
    std::size_t inner_total = 0;
    const Candidate candidate = examine(inner, inner_total);
    if (candidate == Candidate::valid) return Verdict::collision;
    if (candidate == Candidate::incomplete && !header_follows && !end_of_input_) {
      verdict = Verdict::wait;
    }
  }
  return verdict;
}

// Counts a failed candidate and resynchronises past its preamble only. False = wait for bytes.
bool MtParser::reject_candidate(Candidate candidate) {
  switch (candidate) {
    case Candidate::incomplete:
      if (!end_of_input_) return false;
      ++stats_.truncated;
      break;
    case Candidate::oversize: ++stats_.oversize; break;
    case Candidate::bad_checksum: ++stats_.bad_checksum; break;
    case Candidate::valid: break;
  }
  skip(1);
  return true;
}

bool MtParser::next(MtMessage& message) {
  for (;;) {
    seek_preamble();
    if (begin_ == end_) return false;
    std::size_t total = 0;
    const Candidate candidate = examine(begin_, total);
    if (candidate != Candidate::valid) {
      if (!reject_candidate(candidate)) return false;
      continue;
    }
    const Verdict verdict = judge(begin_, total);
    if (verdict == Verdict::wait) return false;
    if (verdict == Verdict::collision) {
      ++stats_.overlapped;
      skip(1);
      continue;
    }
    const std::size_t header =
        buffer_[begin_ + IND_LEN] == EXTLENCODE ? LEN_MSGEXTHEADER : LEN_MSGHEADER;
    message.bid = buffer_[begin_ + 1];
    message.mid = buffer_[begin_ + 2];
    message.data = std::span(buffer_).subspan(begin_ + header, total - header - 1);
    begin_ += total;
    ++stats_.frames;
    return true;
  }
}

}  // namespace gazestab::xsens
