#include "printer/spool/spool_entry.h"

namespace countershade::printer {

std::string_view state_name(SpoolState state) {
  switch (state) {
    case SpoolState::pending:
      return "pending";
    case SpoolState::sending:
      return "sending";
    case SpoolState::completed:
      return "completed";
    case SpoolState::failed:
      return "failed";
    case SpoolState::canceled:
      return "canceled";
  }
  return "failed";
}

std::optional<SpoolState> state_from_name(std::string_view name) {
  for (SpoolState s : {SpoolState::pending, SpoolState::sending, SpoolState::completed,
                       SpoolState::failed, SpoolState::canceled}) {
    if (state_name(s) == name) return s;
  }
  return std::nullopt;
}

}  // namespace countershade::printer
