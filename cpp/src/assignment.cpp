// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/assignment.hpp"
