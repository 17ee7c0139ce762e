#include "server/jobs/printer_profiles.h"

#include <algorithm>

#include "engine/base/errors.h"
#include "engine/printers/builtin_profiles.h"

namespace countershade::server {
namespace {

/// The profile a printer_model param names, when it names one this server knows.
std::optional<PrinterProfile> named_profile(const nlohmann::json& value,
                                            const std::vector<PrinterProfile>& known) {
  try {
    if (value.is_string()) return printer::printer_model(value.get<std::string>(), known);
    if (value.is_object()) return profile_from_json(value, "printer_model");
  } catch (const ParamError&) {
    // Left for the engine, whose message names the field the same way.
  }
  return std::nullopt;
}

}  // namespace

const PrinterProfile& profile_for_printer(const std::vector<printer::PrinterConfig>& printers,
                                          const std::optional<std::string>& target_printer) {
  if (printers.empty()) return default_profile();
  if (!target_printer) return printers.front().model;
  for (const auto& p : printers)
    if (p.name == *target_printer) return p.model;
  return default_profile();
}

std::vector<PrinterProfile> known_profiles(const std::vector<PrinterProfile>& config_profiles,
                                           const std::vector<printer::PrinterConfig>& printers) {
  std::vector<PrinterProfile> known(builtin_profiles().begin(), builtin_profiles().end());
  auto add = [&](const PrinterProfile& profile) {
    const bool listed = std::any_of(known.begin(), known.end(), [&](const PrinterProfile& p) {
      return p.name == profile.name;
    });
    if (!listed) known.push_back(profile);
  };
  for (const auto& profile : config_profiles) add(profile);
  for (const auto& p : printers) add(p.model);
  return known;
}

nlohmann::json with_printer_profile(nlohmann::json params,
                                    const std::vector<printer::PrinterConfig>& printers,
                                    const std::vector<PrinterProfile>& config_profiles,
                                    const std::optional<std::string>& target_printer) {
  if (!params.is_object()) return params;
  const auto given = params.find("printer_model");
  if (given == params.end()) {
    if (!printers.empty())
      params["printer_model"] = printer_model_param(profile_for_printer(printers, target_printer));
    return params;
  }
  const auto named = named_profile(*given, known_profiles(config_profiles, printers));
  if (!named) return params;
  if (target_printer) {
    const PrinterProfile& target = profile_for_printer(printers, target_printer);
    if (!(target == *named))
      throw ParamError("printer_model", "the job prints on " + *target_printer + ", a " +
                                            target.name + ", but printer_model names the " +
                                            named->name + "; give one or the other");
  }
  *given = printer_model_param(*named);
  return params;
}

}  // namespace countershade::server
