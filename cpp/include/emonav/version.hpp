// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file
/// Library version.

namespace emonav {
inline constexpr const char* kVersion = "0.1.0";
}  // namespace emonav
