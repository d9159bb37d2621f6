// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Parameter tables, after OMPL's ParamSet: each Params struct's scalar fields by name, in the
/// struct's order, with their documentation. The one list from which the Python classes (their
/// fields, defaults, docstrings), docs/parameters.md and the CLI's `--gvo` / `--navigator`
/// overrides are made; from C++, set_param() sets a field from text (a configuration file, a
/// ROS parameter) with the same checks and messages.

#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "emonav/error.hpp"

namespace emonav {

struct EnkfParams;
struct PredictionParams;
struct GvoParams;
struct NavigatorParams;
struct SpaceTimeParams;

/// One scalar field: its name, where it lives, what it means (units, range).
template <class P>
struct ParamField {
  using Member = std::variant<double P::*, int P::*, bool P::*, std::uint64_t P::*>;
  const char* name;
  Member member;
  const char* doc;
};

/// The table of a Params struct (EnkfParams, PredictionParams, GvoParams, NavigatorParams,
/// SpaceTimeParams — its
/// scalar fields; the nested structs have their own tables).
template <class P>
const std::vector<ParamField<P>>& param_table();

template <>
const std::vector<ParamField<EnkfParams>>& param_table<EnkfParams>();
template <>
const std::vector<ParamField<PredictionParams>>& param_table<PredictionParams>();
template <>
const std::vector<ParamField<GvoParams>>& param_table<GvoParams>();
template <>
const std::vector<ParamField<NavigatorParams>>& param_table<NavigatorParams>();
template <>
const std::vector<ParamField<SpaceTimeParams>>& param_table<SpaceTimeParams>();

/// The field called `name`; throws invalid_argument naming it and listing the known fields.
template <class P>
const ParamField<P>& param_field(const std::string& name, const char* what) {
  std::string known;
  for (const ParamField<P>& f : param_table<P>()) {
    if (name == f.name) return f;
    known += (known.empty() ? "" : ", ") + std::string(f.name);
  }
  throw invalid_argument(std::string(what) + ": unknown field '" + name + "'; known fields are " +
                         known);
}

/// Sets the field `name` of `p` from `text` ("true"/"false"/"1"/"0" for a flag, a whole number
/// for a count, a number otherwise); throws invalid_argument naming the field and the value. The
/// struct's ranges are checked where it is used (validate()).
template <class P>
void set_param(P& p, const std::string& name, const std::string& text, const char* what = "") {
  const ParamField<P>& f = param_field<P>(name, what);
  std::istringstream in(text);
  std::visit(
      [&](auto member) {
        using T = std::remove_reference_t<decltype(p.*member)>;
        if constexpr (std::is_same_v<T, bool>) {
          EMONAV_CHECK(text == "true" || text == "false" || text == "1" || text == "0",
                       what << " " << name << " must be true or false, got '" << text << "'");
          p.*member = text == "true" || text == "1";
        } else {
          T value{};
          // An unsigned count must not read "-1" as its largest value.
          const bool negative = std::is_unsigned_v<T> && text.find('-') != std::string::npos;
          EMONAV_CHECK(!negative && (in >> value) && (in >> std::ws).eof(),
                       what << " " << name << " must be "
                            << (std::is_integral_v<T> ? "an integer" : "a number") << ", got '"
                            << text << "'");
          p.*member = value;
        }
      },
      f.member);
}

/// The largest count parameter check_magnitudes() accepts.
inline constexpr int kMaxCountParameter = 1000000;

/// Throws invalid_argument "<what> <field> must be <= 1e+06 in magnitude, got v" for the first
/// finite number field of `p` beyond kMaxParameter, or count field beyond kMaxCountParameter:
/// every Params struct's validate() calls it first, so that no parameter is large enough for a
/// product of parameters to overflow. Infinities and NaN are left to validate()'s own checks
/// (some fields take +inf as "none"); unsigned fields (seeds) are not bounded.
template <class P>
void check_magnitudes(const P& p, const char* what) {
  for (const ParamField<P>& f : param_table<P>())
    std::visit(
        [&](auto member) {
          using T = std::remove_cv_t<std::remove_reference_t<decltype(p.*member)>>;
          if constexpr (std::is_same_v<T, double>) {
            const double v = p.*member;
            EMONAV_CHECK(!std::isfinite(v) || std::abs(v) <= kMaxParameter,
                         what << (*what ? " " : "") << f.name << " must be <= " << kMaxParameter
                              << " in magnitude, got " << v);
          } else if constexpr (std::is_same_v<T, int>) {
            EMONAV_CHECK(p.*member <= kMaxCountParameter,
                         what << (*what ? " " : "") << f.name
                              << " must be <= " << kMaxCountParameter << ", got " << p.*member);
          }
        },
        f.member);
}

}  // namespace emonav
