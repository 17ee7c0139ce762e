#include "server/jobs/printer_radius.h"

namespace countershade::server {

nlohmann::json with_printer_radius(nlohmann::json params,
                                   const std::vector<printer::PrinterConfig>& printers,
                                   const std::optional<std::string>& target_printer) {
  if (!params.is_object() || printers.empty()) return params;
  const auto scattering = params.find("scattering");
  if (scattering != params.end() && (!scattering->is_object() || scattering->contains("radius_mm")))
    return params;
  const printer::PrinterConfig* chosen = &printers.front();
  if (target_printer) {
    chosen = nullptr;
    for (const auto& p : printers)
      if (p.name == *target_printer) chosen = &p;
  }
  if (chosen == nullptr || !chosen->scattering_radius_mm) return params;
  params["scattering"]["radius_mm"] = *chosen->scattering_radius_mm;
  return params;
}

}  // namespace countershade::server
