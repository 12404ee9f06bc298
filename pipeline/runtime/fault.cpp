// FaultReason names; see fault.hpp.
#include "linenav/pipeline/runtime/fault.hpp"

#include <array>

namespace linenav::pipeline {

namespace {

constexpr std::array<FaultReason, 11> kAll = {
    FaultReason::none,
    FaultReason::operator_request,
    FaultReason::robot_estop,
    FaultReason::robot_link_lost,
    FaultReason::stage_stall,
    FaultReason::camera_lost,
    FaultReason::deadline_missed,
    FaultReason::localization_lost,
    FaultReason::end_of_map,
    FaultReason::unclean_restart,
    FaultReason::unknown,
};

}  // namespace

const char* toString(FaultReason r) noexcept {
  switch (r) {
    case FaultReason::none:
      return "none";
    case FaultReason::operator_request:
      return "operator_request";
    case FaultReason::robot_estop:
      return "robot_estop";
    case FaultReason::robot_link_lost:
      return "robot_link_lost";
    case FaultReason::stage_stall:
      return "stage_stall";
    case FaultReason::camera_lost:
      return "camera_lost";
    case FaultReason::deadline_missed:
      return "deadline_missed";
    case FaultReason::localization_lost:
      return "localization_lost";
    case FaultReason::end_of_map:
      return "end_of_map";
    case FaultReason::unclean_restart:
      return "unclean_restart";
    case FaultReason::unknown:
      return "unknown";
  }
  return "unknown";
}

std::optional<FaultReason> faultReasonFromString(std::string_view name) noexcept {
  for (const FaultReason r : kAll) {
    if (name == toString(r)) return r;
  }
  return std::nullopt;
}

}  // namespace linenav::pipeline
