// An input refused as given (a bad argument, a refused file): every program exits 2 on it
// (docs/cli.md), where any other failure while running is 1.
#pragma once

#include <stdexcept>
#include <string>

namespace gazestab {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace gazestab
