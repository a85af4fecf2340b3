// tools/vcan/xstate_pad.c, the LD_PRELOAD shim that lets user-mode Linux write a short XSAVE
// area on hosts with a larger one (AMX). No AMX host needed: a write shorter than this host's
// area meets the same EFAULT that UML's 2696 bytes meet on an AMX host, so the tests write the
// legacy area plus the XSAVE header only (576 bytes) and check what the shim makes of it.
#include <dlfcn.h>
#include <elf.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/ptrace.h>
#include <sys/syscall.h>
#include <sys/uio.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace {

constexpr std::size_t kXmm0 = 160;      // FXSAVE layout: XMM0 at byte 160
constexpr std::size_t kYmm0High = 576;  // standard XSAVE format: AVX state (YMM_Hi128) at 576
constexpr std::size_t kShortWrite = 576;

using PtraceFn = long (*)(enum __ptrace_request, ...);  // as glibc declares ptrace

/// A child stopped under ptrace with 0x5a in every byte of YMM0 (both halves).
class StoppedChild {
 public:
  StoppedChild() {
    pid_ = ::fork();
    if (pid_ == 0) {
      ::ptrace(PTRACE_TRACEME, 0, nullptr, nullptr);
      alignas(32) std::array<std::uint8_t, 32> pattern;
      pattern.fill(0x5a);
      // The kill(SIGSTOP) syscall straight after the load: no library code to touch YMM0.
      const long pid = ::getpid();
      long ret;
      asm volatile("vmovdqu %1, %%ymm0\n\tsyscall"
                   : "=a"(ret)
                   : "m"(pattern), "a"(long{SYS_kill}), "D"(pid), "S"(long{SIGSTOP})
                   : "rcx", "r11", "memory", "xmm0");
      ::_exit(0);
    }
    int status = 0;
    ::waitpid(pid_, &status, 0);
    stopped_ = WIFSTOPPED(status);
  }
  ~StoppedChild() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  StoppedChild(const StoppedChild&) = delete;
  StoppedChild& operator=(const StoppedChild&) = delete;
  pid_t pid() const { return pid_; }
  bool stopped() const { return stopped_; }

 private:
  pid_t pid_ = -1;
  bool stopped_ = false;
};

std::vector<std::uint8_t> get_xstate(pid_t pid) {
  std::vector<std::uint8_t> area(1 << 16);
  iovec iov{area.data(), area.size()};
  if (::ptrace(PTRACE_GETREGSET, pid, reinterpret_cast<void*>(NT_X86_XSTATE), &iov) != 0) return {};
  area.resize(iov.iov_len);
  return area;
}

long set_xstate(PtraceFn fn, pid_t pid, std::vector<std::uint8_t>& area, std::size_t length) {
  iovec iov{area.data(), length};
  return fn(PTRACE_SETREGSET, pid, reinterpret_cast<void*>(NT_X86_XSTATE), &iov);
}

class XstatePad : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!__builtin_cpu_supports("avx")) GTEST_SKIP() << "no AVX on this CPU: nothing beyond the legacy area";
    handle_ = ::dlopen(GAZESTAB_XSTATE_PAD_SO, RTLD_NOW | RTLD_LOCAL);
    ASSERT_NE(handle_, nullptr) << ::dlerror();
    padded_ = reinterpret_cast<PtraceFn>(::dlsym(handle_, "ptrace"));
    ASSERT_NE(padded_, nullptr);
    ASSERT_TRUE(child_.stopped());
    area_ = get_xstate(child_.pid());
    ASSERT_GT(area_.size(), kYmm0High + 16) << "no AVX state in this host's XSAVE area";
  }
  void TearDown() override {
    if (handle_ != nullptr) ::dlclose(handle_);
  }

  void* handle_ = nullptr;
  PtraceFn padded_ = nullptr;
  StoppedChild child_;
  std::vector<std::uint8_t> area_;
};

TEST_F(XstatePad, TheHostRefusesAShortWriteAsOnAnAmxHost) {
  errno = 0;
  EXPECT_EQ(set_xstate(&::ptrace, child_.pid(), area_, kShortWrite), -1);
  EXPECT_EQ(errno, EFAULT) << "UML's 'ptrace set fp regs failed, errno = 14'";
}

TEST_F(XstatePad, AShortWriteSetsItsPrefixAndKeepsTheRest) {
  std::memset(&area_[kXmm0], 0xa5, 16);
  ASSERT_EQ(set_xstate(padded_, child_.pid(), area_, kShortWrite), 0) << std::strerror(errno);
  const auto after = get_xstate(child_.pid());
  ASSERT_EQ(after.size(), area_.size());
  for (std::size_t i = 0; i < 16; ++i) {
    EXPECT_EQ(after[kXmm0 + i], 0xa5) << "XMM0 byte " << i << " not written";
    EXPECT_EQ(after[kYmm0High + i], 0x5a) << "upper YMM0 byte " << i << " lost";
  }
}

TEST_F(XstatePad, AFullWritePassesThrough) {
  std::memset(&area_[kYmm0High], 0x3c, 16);
  ASSERT_EQ(set_xstate(padded_, child_.pid(), area_, area_.size()), 0) << std::strerror(errno);
  const auto after = get_xstate(child_.pid());
  ASSERT_EQ(after.size(), area_.size());
  for (std::size_t i = 0; i < 16; ++i) EXPECT_EQ(after[kYmm0High + i], 0x3c) << "upper YMM0 byte " << i;
}

TEST_F(XstatePad, OtherRequestsPassThrough) {
  errno = 0;
  const long word = padded_(PTRACE_PEEKUSER, child_.pid(), nullptr, nullptr);
  EXPECT_EQ(errno, 0) << "PTRACE_PEEKUSER through the shim: " << std::strerror(errno);
  EXPECT_EQ(word, ::ptrace(PTRACE_PEEKUSER, child_.pid(), nullptr, nullptr));
}

TEST(XstateSize, TheProbeReportsTheHostsArea) {
  FILE* probe = ::popen(GAZESTAB_XSTATE_SIZE_EXE, "r");
  ASSERT_NE(probe, nullptr);
  unsigned long size = 0;
  const int got = std::fscanf(probe, "%lu", &size);
  ASSERT_EQ(::pclose(probe), 0);
  ASSERT_EQ(got, 1);
  StoppedChild child;
  ASSERT_TRUE(child.stopped());
  EXPECT_EQ(size, get_xstate(child.pid()).size());
  std::printf("[ host ] XSAVE area for ptrace: %lu bytes (UML 6.1 writes 2696: the shim is %s)\n", size,
              size > 2696 ? "needed" : "not needed");
}

}  // namespace
