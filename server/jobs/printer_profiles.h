#pragma once
// Which printer profile a job or a build is for (issue 16), resolved here because only the
// server knows the printers: a job's own printer_model (a built-in name, one of the config's
// "profiles" or a printer's inline profile by name, or a whole profile), else the profile of the
// printer it will print on (its "print" request), else of the first configured printer (the only
// one, on most servers), else the default. The resolved profile is written into the params the job
// keeps (a built-in by name, any other in full), so the engine sizes, checks and estimates for it
// without knowing the config, and a job shows what it was accepted with even if the config changes
// later.

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/printers/printer_profile.h"
#include "printer/printer_config.h"

namespace countershade::server {

/// The target printer's profile; without a target the first printer's; without printers the
/// default profile. An unknown target also gives the default (the print request's check
/// reports it).
const PrinterProfile& profile_for_printer(const std::vector<printer::PrinterConfig>& printers,
                                          const std::optional<std::string>& target_printer);

/// Every profile this server knows, each name once: the built-in ones, the config's own, then
/// those its printers define inline.
std::vector<PrinterProfile> known_profiles(const std::vector<PrinterProfile>& config_profiles,
                                           const std::vector<printer::PrinterConfig>& printers);

/// The params with printer_model resolved as above. Throws ParamError("printer_model") when
/// it names a profile other than that of the printer the job prints on: a part sized for one
/// printer may not fit another. Params that are not an object, or a printer_model the engine
/// will refuse, are left for the engine's validation to report.
nlohmann::json with_printer_profile(nlohmann::json params,
                                    const std::vector<printer::PrinterConfig>& printers,
                                    const std::vector<PrinterProfile>& config_profiles,
                                    const std::optional<std::string>& target_printer);

}  // namespace countershade::server
