#pragma once
// The printer profiles countershade ships, each figure from the maker's published
// specification as deploy/printers.md cites it. "z450" is the default: the paper's printer.

#include <span>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "engine/printers/printer_profile.h"

namespace countershade {

/// Every built-in profile, the default first.
std::span<const PrinterProfile> builtin_profiles();

/// The ZCorp Z450 (paper, section 4): what a job without a printer is sized and estimated for.
const PrinterProfile& default_profile();

/// The built-in profile of that name, or nullptr.
const PrinterProfile* find_builtin_profile(std::string_view name);

/// The built-in profile of that name; throws ParamError(field) naming the known ones.
const PrinterProfile& builtin_profile(std::string_view name, const std::string& field);

/// How job params name a profile (their "printer_model"): a built-in one by its name, any
/// other (a user's, or a built-in name with other figures) in full, as profile_to_json.
nlohmann::json printer_model_param(const PrinterProfile& profile);

/// "z450, projet-cjp-660pro, ..." for messages.
std::string builtin_profile_names();

}  // namespace countershade
