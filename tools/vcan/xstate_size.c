// Prints the size in bytes of this host's ptrace NT_X86_XSTATE register set: the XSAVE area that
// the host kernel's PTRACE_SETREGSET insists on (tools/vcan.sh compares it with UML's 2696).
#include <elf.h>
#include <signal.h>
#include <stdio.h>
#include <sys/ptrace.h>
#include <sys/uio.h>
#include <sys/wait.h>
#include <unistd.h>

int main(void) {
  pid_t child = fork();
  if (child < 0) {
    perror("fork");
    return 1;
  }
  if (child == 0) {
    ptrace(PTRACE_TRACEME, 0, NULL, NULL);
    raise(SIGSTOP);
    _exit(0);
  }
  int status;
  waitpid(child, &status, 0);
  static unsigned char area[1 << 16];
  struct iovec iov = {area, sizeof area};
  long rc = ptrace(PTRACE_GETREGSET, child, (void *)NT_X86_XSTATE, &iov);
  if (rc != 0) perror("PTRACE_GETREGSET(NT_X86_XSTATE)");
  kill(child, SIGKILL);
  waitpid(child, &status, 0);
  if (rc != 0) return 1;
  printf("%zu\n", iov.iov_len);
  return 0;
}
