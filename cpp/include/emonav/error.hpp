// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Errors and precondition checks. Every check quotes the values that failed it, so the message
/// can be pasted into a test. `invalid_argument` derives from std::invalid_argument, which the
/// Python bindings turn into ValueError.

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace emonav {

/// Thrown when an argument or parameter is outside its documented range.
class invalid_argument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace emonav

/// Throws emonav::invalid_argument with a streamed message when cond is false, e.g.
/// `EMONAV_CHECK(radius > 0, "radius must be > 0, got " << radius)`.
#define EMONAV_CHECK(cond, msg)                                     \
  do {                                                              \
    if (!(cond)) {                                                  \
      std::ostringstream emonav_check_stream_;                      \
      emonav_check_stream_ << msg;                                  \
      throw ::emonav::invalid_argument(emonav_check_stream_.str()); \
    }                                                               \
  } while (false)

namespace emonav {

/// The largest value check_positive() and check_non_negative() accept: a physical parameter
/// (a length in metres, a duration in seconds, a weight) beyond a million is a typo, and
/// accepting it lets products of parameters overflow.
inline constexpr double kMaxParameter = 1e6;

/// Throws invalid_argument "<what> must be > 0, got <value>" unless value > 0 (NaN fails), and
/// "<what> must be <= 1e+06, got <value>" beyond kMaxParameter.
inline void check_positive(double value, const char* what) {
  EMONAV_CHECK(value > 0, what << " must be > 0, got " << value);
  EMONAV_CHECK(value <= kMaxParameter,
               what << " must be <= " << kMaxParameter << ", got " << value);
}

/// Throws invalid_argument "<what> must be >= 0, got <value>" unless value ≥ 0 (NaN fails), and
/// "<what> must be <= 1e+06, got <value>" beyond kMaxParameter.
inline void check_non_negative(double value, const char* what) {
  EMONAV_CHECK(value >= 0, what << " must be >= 0, got " << value);
  EMONAV_CHECK(value <= kMaxParameter,
               what << " must be <= " << kMaxParameter << ", got " << value);
}

}  // namespace emonav
