// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/negotiation.hpp"

#include <algorithm>

#include "emonav/error.hpp"

namespace emonav {

void validate(const NegotiationParams& p) {
  check_positive(p.after, "navigator negotiate_after");
  check_positive(p.progress, "navigator negotiate_progress");
  check_non_negative(p.ramp, "navigator negotiate_ramp");
  check_positive(p.within, "navigator negotiate_within");
}

Negotiation::Negotiation(const NegotiationParams& params) : params_(params) { validate(params_); }

void Negotiation::clear() {
  has_reference_ = false;
  share_ = 1.0;
}

double Negotiation::update(double time, double to_goal) {
  if (to_goal > params_.within) {  // the final approach only
    clear();
    return share_;
  }
  if (!has_reference_ || to_goal <= reference_to_goal_ - params_.progress) {
    has_reference_ = true;
    reference_time_ = time;
    reference_to_goal_ = to_goal;
  } else if (params_.ramp > 0 && time - reference_time_ > params_.after) {
    const double since = std::max(last_time_, reference_time_ + params_.after);
    share_ = std::max(0.0, share_ - (time - since) / params_.ramp);
  }
  last_time_ = time;
  return share_;
}

}  // namespace emonav
