// SPDX-License-Identifier: MIT
// FaultReason names; see fault.hpp.
#include "linenav/pipeline/runtime/fault.hpp"

#include "linenav/core/enum_names.hpp"

namespace linenav::pipeline {

namespace {

constexpr core::EnumNames<FaultReason, 11> kFaultReasonNames{
    {"none", "operator_request", "robot_estop", "robot_link_lost", "stage_stall", "camera_lost", "deadline_missed",
     "localization_lost", "end_of_map", "unclean_restart", "unknown"}};
static_assert(kFaultReasonNames.size() == static_cast<std::size_t>(FaultReason::unknown) + 1);

}  // namespace

const char* toString(FaultReason r) noexcept {
  return kFaultReasonNames.name(r);
}

std::optional<FaultReason> faultReasonFromString(std::string_view name) noexcept {
  return kFaultReasonNames.parse(name);
}

}  // namespace linenav::pipeline
