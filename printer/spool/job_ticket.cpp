#include "printer/spool/job_ticket.h"

namespace countershade::printer {
namespace {

// report/a/b/c as a number, if it is one.
std::optional<double> number_at(const nlohmann::json& report,
                                const nlohmann::json::json_pointer& at) {
  try {
    if (!report.contains(at)) return std::nullopt;
    const auto& value = report.at(at);
    if (value.is_number()) return value.get<double>();
  } catch (const nlohmann::json::exception&) {
    // A path through a non-object (e.g. "estimate": 3) is simply absent.
  }
  return std::nullopt;
}

}  // namespace

nlohmann::json make_ticket(const TicketInfo& info, const PrinterModel& model) {
  nlohmann::json t = {{"job_id", info.job_id}, {"part_name", info.part_name}};
  if (info.size_x_mm && info.size_y_mm && info.size_z_mm) {
    t["size_mm"] = {*info.size_x_mm, *info.size_y_mm, *info.size_z_mm};
  }
  if (info.layers) t["layers"] = *info.layers;
  if (info.layer_mm) t["layer_mm"] = *info.layer_mm;
  if (info.estimated_minutes) t["estimated_minutes"] = *info.estimated_minutes;
  if (info.drying_minutes) t["drying_minutes"] = *info.drying_minutes;
  t["params"] = info.params;
  t["printer_model"] = model.name;
  return t;
}

TicketInfo ticket_info_from_report(const nlohmann::json& report, std::string job_id,
                                   std::string part_name) {
  using P = nlohmann::json::json_pointer;
  TicketInfo info;
  info.job_id = std::move(job_id);
  info.part_name = std::move(part_name);
  if (!report.is_object()) return info;
  info.size_x_mm = number_at(report, P("/estimate/size_mm/x"));
  info.size_y_mm = number_at(report, P("/estimate/size_mm/y"));
  info.size_z_mm = number_at(report, P("/estimate/size_mm/z"));
  if (const auto layers = number_at(report, P("/estimate/layers")))
    info.layers = static_cast<long>(*layers);
  info.layer_mm = number_at(report, P("/estimate/layer_mm"));
  info.estimated_minutes = number_at(report, P("/estimate/print_minutes/nominal"));
  info.drying_minutes = number_at(report, P("/estimate/drying_minutes"));
  if (report.contains("params") && report["params"].is_object()) info.params = report["params"];
  return info;
}

}  // namespace countershade::printer
