#pragma once
// The job ticket that travels with a print (the hot folder's "<job>.<entry>.json"): what the
// operator at the printer needs to know without opening the file.
//   {"job_id", "part_name", "size_mm": [x, y, z], "layers", "layer_mm", "estimated_minutes",
//    "drying_minutes", "params", "printer_model"}
// A build's ticket (several jobs packed into one print) adds "parts": the jobs' ids, and its
// job_id is the build's.
// Absent values are left out. The spooler adds "spool_entry" when it sends.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/pipeline/enhance_report.h"
#include "engine/printers/builtin_profiles.h"

namespace countershade::printer {

struct TicketInfo {
  std::string job_id;
  std::string part_name;
  std::optional<double> size_x_mm, size_y_mm, size_z_mm;
  std::optional<long> layers;
  std::optional<double> layer_mm;
  std::optional<double> estimated_minutes;
  std::optional<double> drying_minutes;
  nlohmann::json params = nlohmann::json::object();
  std::vector<std::string> part_job_ids = {};  // a build's parts; empty for one job's print
};

nlohmann::json make_ticket(const TicketInfo& info, const PrinterProfile& model = default_profile());

/// A ticket with names only, for a print whose report is not at hand.
TicketInfo ticket_info(std::string job_id, std::string part_name);

/// Fills a ticket from the engine's report (enhance --report, or the server's job report; read
/// saved ones with report_from_json, which names what a broken one lacks): the part's size,
/// layers, layer thickness, nominal print minutes, drying minutes and the parameters.
TicketInfo ticket_info_from_report(const EnhanceReport& report, std::string job_id,
                                   std::string part_name);

}  // namespace countershade::printer
