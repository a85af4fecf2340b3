// LD_PRELOAD shim that lets Debian's user-mode Linux 6.1 boot on hosts whose XSAVE area is larger
// than UML's fixed 2696-byte buffer (11008 bytes with AMX). UML writes each guest process's FPU
// state with PTRACE_SETREGSET(NT_X86_XSTATE) and that buffer, but the host kernel accepts only
// its own full size (arch/x86/kernel/fpu/regset.c, else EFAULT), so UML dies at boot with
// "ptrace set fp regs failed, errno = 14". A short write is padded here: the tracee's full
// current state is read back, UML's prefix is laid over it and the whole area is written.
// Built and preloaded by tools/vcan.sh only where the host's area is larger than UML's.
#define _GNU_SOURCE
#include <dlfcn.h>
#include <elf.h>
#include <stdarg.h>
#include <string.h>
#include <sys/ptrace.h>
#include <sys/types.h>
#include <sys/uio.h>

typedef long (*ptrace_fn)(enum __ptrace_request, pid_t, void *, void *);

// Larger than any XSAVE area so far (AMX: 11008 bytes). Static, not on the stack: UML calls
// ptrace from its own 16 KiB kernel stacks, always from one host thread (UML 6.1 is UP).
static unsigned char full_area[1 << 16];
static size_t host_size;

static ptrace_fn real_ptrace(void) {
  static ptrace_fn fn;
  if (!fn) *(void **)&fn = dlsym(RTLD_NEXT, "ptrace");  // POSIX's way past ISO C's cast rule
  return fn;
}

static long set_xstate_padded(pid_t pid, struct iovec *caller) {
  if (host_size != 0 && caller->iov_len >= host_size)
    return real_ptrace()(PTRACE_SETREGSET, pid, (void *)NT_X86_XSTATE, caller);
  struct iovec full = {full_area, sizeof full_area};
  long rc = real_ptrace()(PTRACE_GETREGSET, pid, (void *)NT_X86_XSTATE, &full);
  if (rc != 0 || caller->iov_len >= full.iov_len)
    return real_ptrace()(PTRACE_SETREGSET, pid, (void *)NT_X86_XSTATE, caller);
  host_size = full.iov_len;
  memcpy(full_area, caller->iov_base, caller->iov_len);
  return real_ptrace()(PTRACE_SETREGSET, pid, (void *)NT_X86_XSTATE, &full);
}

long ptrace(enum __ptrace_request request, ...) {
  va_list args;
  va_start(args, request);
  pid_t pid = va_arg(args, pid_t);
  void *addr = va_arg(args, void *);
  void *data = va_arg(args, void *);
  va_end(args);
  if (request == PTRACE_SETREGSET && (size_t)addr == NT_X86_XSTATE)
    return set_xstate_padded(pid, data);
  return real_ptrace()(request, pid, addr, data);
}
