#pragma once
// A job takes its printer's calibrated material (issue 11): a job whose params set no
// scattering.radius_mm gets the scattering_radius_mm of the printer it is for (its "print"
// request), or, when it names none, of the first configured printer (the only one, on most
// servers). The radius is written into the params the job keeps, so a job runs, and shows,
// exactly what it was accepted with even if the config changes later. A printer without a
// calibrated radius leaves the engine's default.

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "printer/printer_config.h"

namespace countershade::server {

/// The params with scattering.radius_mm filled in as above; unchanged when they set it, when
/// "scattering" is not an object (the engine's validation reports that), or when the printer has
/// no radius.
nlohmann::json with_printer_radius(nlohmann::json params,
                                   const std::vector<printer::PrinterConfig>& printers,
                                   const std::optional<std::string>& target_printer);

}  // namespace countershade::server
