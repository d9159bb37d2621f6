// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
// Helpers shared by the C++ tests.

#include <functional>
#include <string>

#include "emonav/error.hpp"

namespace emonav::testing {

/// The message of the emonav::invalid_argument that `f` throws, or "<no error>".
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const invalid_argument& e) {
    return e.what();
  }
  return "<no error>";
}

}  // namespace emonav::testing
