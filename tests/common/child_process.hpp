// The tests' child processes: tools/common/process.hpp (shared with the fault tools).
#pragma once

#include "process.hpp"  // tools/common, on every test's include path

namespace gazestab::test {
using tools::ChildIo;
using tools::ChildProcess;
using tools::piped;
using tools::stdout_piped;
using tools::stdout_to;
}  // namespace gazestab::test
