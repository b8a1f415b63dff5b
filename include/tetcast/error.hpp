#pragma once
// Errors raised by tetcast. Every message names what was being read or
// done and what is wrong, so it can be shown to a user as is.
#include <stdexcept>
#include <string>

namespace tetcast {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace tetcast
