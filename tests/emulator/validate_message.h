// The message an options struct's Validate() throws, or "" when it accepts the options: what the
// emulator's option tests check a bad field's error against.
#pragma once

#include <string>

#include "evtraj/core/util/error.h"

namespace evtraj::emulator::testing {

template <typename Options>
std::string ValidateMessage(const Options& options) {
  try {
    options.Validate();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace evtraj::emulator::testing
