#include "printer/spool/job_ticket.h"

namespace countershade::printer {

nlohmann::json make_ticket(const TicketInfo& info, const PrinterProfile& model) {
  nlohmann::json t = {{"job_id", info.job_id}, {"part_name", info.part_name}};
  if (info.size_x_mm && info.size_y_mm && info.size_z_mm) {
    t["size_mm"] = {*info.size_x_mm, *info.size_y_mm, *info.size_z_mm};
  }
  if (info.layers) t["layers"] = *info.layers;
  if (info.layer_mm) t["layer_mm"] = *info.layer_mm;
  if (info.estimated_minutes) t["estimated_minutes"] = *info.estimated_minutes;
  if (info.drying_minutes) t["drying_minutes"] = *info.drying_minutes;
  t["params"] = info.params;
  if (!info.part_job_ids.empty()) t["parts"] = info.part_job_ids;
  t["printer_model"] = model.name;
  return t;
}

TicketInfo ticket_info(std::string job_id, std::string part_name) {
  TicketInfo info;
  info.job_id = std::move(job_id);
  info.part_name = std::move(part_name);
  return info;
}

TicketInfo ticket_info_from_report(const EnhanceReport& report, std::string job_id,
                                   std::string part_name) {
  const PrintSummary& print = report.estimate;
  TicketInfo info = ticket_info(std::move(job_id), std::move(part_name));
  info.size_x_mm = print.size_mm.x;
  info.size_y_mm = print.size_mm.y;
  info.size_z_mm = print.size_mm.z;
  info.layers = print.estimate.layers;
  info.layer_mm = print.estimate.layer_mm;
  info.estimated_minutes = print.estimate.minutes_nominal;
  info.drying_minutes = print.estimate.drying_minutes;
  info.params = params_to_json(report.params);
  return info;
}

}  // namespace countershade::printer
