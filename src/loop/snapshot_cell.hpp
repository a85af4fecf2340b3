// One writer publishes a trivially copyable value, any thread reads the latest whole copy: a
// sequence lock over atomic words (a torn copy is detected and read again). The writer never
// waits and never allocates: real-time safe. Readers retry while a write is in progress.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace gazestab::loop {

template <typename T>
class SnapshotCell {
  static_assert(std::is_trivially_copyable_v<T>, "snapshots are copied word by word");
  static constexpr std::size_t kWords = (sizeof(T) + 7) / 8;

 public:
  /// Writer side (one thread). Real-time safe.
  void publish(const T& value) noexcept {
    std::array<std::uint64_t, kWords> words{};
    std::memcpy(words.data(), &value, sizeof(T));
    const std::uint64_t seq = seq_.load(std::memory_order_relaxed);
    seq_.store(seq + 1, std::memory_order_relaxed);  // odd: a write in progress
    // Release stores, not a fence (which ThreadSanitizer does not model): a reader that sees a
    // new word sees the odd count too, and reads again.
    for (std::size_t i = 0; i < kWords; ++i) words_[i].store(words[i], std::memory_order_release);
    seq_.store(seq + 2, std::memory_order_release);
  }

  /// Reader side (any thread): the latest complete value; false before the first publish.
  bool read(T& out) const noexcept {
    std::array<std::uint64_t, kWords> words{};
    for (;;) {
      const std::uint64_t before = seq_.load(std::memory_order_acquire);
      if (before == 0) return false;
      if (before % 2 != 0) continue;
      for (std::size_t i = 0; i < kWords; ++i) words[i] = words_[i].load(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == before) break;
    }
    std::memcpy(static_cast<void*>(&out), words.data(), sizeof(T));
    return true;
  }

 private:
  std::atomic<std::uint64_t> seq_{0};
  std::array<std::atomic<std::uint64_t>, kWords> words_{};
};

}  // namespace gazestab::loop
