#include "server/jobs/print_service.h"

#include "engine/base/errors.h"
#include "printer/spool/job_ticket.h"
#include "server/jobs/service_error.h"
#include "server/log.h"

namespace countershade::server {
namespace {

ServiceError bad_print(const std::string& field, const std::string& message) {
  return ServiceError(ServiceErrorCode::bad_params, message, field);
}

printer::SpoolerOptions spooler_options(const std::filesystem::path& database,
                                        std::shared_ptr<printer::SpoolStore> store,
                                        std::size_t spool_capacity,
                                        std::function<void(const std::string&)> on_job_change) {
  printer::SpoolerOptions options;
  options.database = database;
  options.store = std::move(store);
  options.max_active = spool_capacity;
  options.on_change = [notify = std::move(on_job_change)](const printer::SpoolEntry& entry) {
    log_spool_change(entry);  // one line per print event of the job
    if (notify) notify(entry.job_id);
  };
  return options;
}

}  // namespace

PrintService::PrintService(std::vector<printer::PrinterConfig> printers,
                           const std::filesystem::path& database,
                           std::shared_ptr<printer::SpoolStore> store, std::size_t spool_capacity,
                           std::function<void(const std::string& job_id)> on_job_change)
    : printers_(printers),
      spooler_(std::move(printers), spooler_options(database, std::move(store), spool_capacity,
                                                    std::move(on_job_change))) {}

void PrintService::start() {
  spooler_.start();
}

void PrintService::stop() {
  spooler_.stop(printer::Spooler::StopMode::abort);
}

const printer::PrinterConfig* PrintService::find(const std::string& name) const {
  for (const auto& p : printers_) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

void PrintService::require_printer(const std::string& name, const std::string& field) const {
  if (find(name)) return;
  std::string known;
  for (const auto& p : printers_) known += (known.empty() ? "" : ", ") + p.name;
  throw ServiceError(ServiceErrorCode::unknown_printer,
                     "no printer named '" + name +
                         "' (configured: " + (known.empty() ? std::string("none") : known) + ")",
                     field);
}

std::optional<PrintRequest> PrintService::take_print_request(nlohmann::json& params) const {
  if (!params.is_object()) return std::nullopt;
  const auto it = params.find("print");
  if (it == params.end()) return std::nullopt;
  const nlohmann::json request = *it;
  params.erase(it);
  if (!request.is_object()) throw bad_print("print", "print must be an object {\"printer\": NAME}");
  for (const auto& [key, value] : request.items()) {
    if (key != "printer") throw bad_print("print." + key, "unknown key (print takes only printer)");
  }
  if (!request.contains("printer") || !request["printer"].is_string()) {
    throw bad_print("print.printer", "print.printer must be a printer's name (a string)");
  }
  PrintRequest print{request["printer"].get<std::string>()};
  require_printer(print.printer, "print.printer");
  return print;
}

void PrintService::check_prepared_for(const api::Job& job, const std::string& printer) const {
  require_printer(printer, "printer");
  const EnhanceReport report = report_from_json(job.report);
  const PrinterProfile& model = find(printer)->model;
  // Sized and estimated for one printer, a part may not fit another (or print in its time).
  if (!(report.params.printer == model))
    throw ServiceError(ServiceErrorCode::bad_params,
                       "job " + job.id + " was prepared for the " + report.params.printer.name +
                           " and " + printer + " is a " + model.name +
                           "; run the job again with printer_model " + model.name,
                       "printer");
}

printer::SpoolEntry PrintService::submit(const api::Job& job, const std::string& printer,
                                         const std::filesystem::path& print_file,
                                         printer::Spooler::Resubmit resubmit) {
  check_prepared_for(job, printer);
  const EnhanceReport report = report_from_json(job.report);
  const PrinterProfile& model = find(printer)->model;
  const auto ticket =
      printer::make_ticket(printer::ticket_info_from_report(report, job.id, job.filename), model);
  try {
    return spooler_.submit(job.id, printer, print_file, ticket, resubmit);
  } catch (...) {
    throw_as_service_error(std::current_exception());
  }
}

printer::SpoolEntry PrintService::submit_build(const api::Build& build, const std::string& printer,
                                               const std::filesystem::path& print_file) {
  require_printer(printer, "printer");
  const nlohmann::json& report = build.report;
  printer::TicketInfo info = printer::ticket_info(
      build.id, "build of " + std::to_string(report.at("parts").size()) + " parts");
  const auto& size = report.at("bed_used_mm");
  info.size_x_mm = size.at(0).get<double>();
  info.size_y_mm = size.at(1).get<double>();
  info.size_z_mm = report.at("height_mm").get<double>();
  info.layers = report.at("layers").get<long>();
  info.layer_mm = report.at("layer_mm").get<double>();
  info.estimated_minutes = report.at("print_minutes").at("nominal").get<double>();
  info.drying_minutes = report.at("drying_minutes").get<double>();
  info.params = {{"gap_mm", build.request.gap_mm},
                 {"rotate", std::string(api::to_string(build.request.rotate))}};
  for (const auto& part : report.at("parts")) info.part_job_ids.push_back(part.at("job_id"));
  try {
    return spooler_.submit(build.id, printer, print_file,
                           printer::make_ticket(info, find(printer)->model));
  } catch (...) {
    throw_as_service_error(std::current_exception());
  }
}

std::optional<printer::SpoolEntry> PrintService::newest_entry(
    const std::string& job_id, const std::optional<std::string>& printer) const {
  auto entries = spooler_.list(printer, job_id, 1);
  if (entries.empty()) return std::nullopt;
  return std::move(entries.front());
}

api::SpoolState to_api(printer::SpoolState state) {
  switch (state) {
    case printer::SpoolState::pending:
      return api::SpoolState::pending;
    case printer::SpoolState::sending:
      return api::SpoolState::sending;
    case printer::SpoolState::completed:
      return api::SpoolState::completed;
    case printer::SpoolState::failed:
      return api::SpoolState::failed;
    case printer::SpoolState::canceled:
      return api::SpoolState::canceled;
  }
  return api::SpoolState::failed;
}

printer::SpoolState from_api(api::SpoolState state) {
  switch (state) {
    case api::SpoolState::pending:
      return printer::SpoolState::pending;
    case api::SpoolState::sending:
      return printer::SpoolState::sending;
    case api::SpoolState::completed:
      return printer::SpoolState::completed;
    case api::SpoolState::failed:
      return printer::SpoolState::failed;
    case api::SpoolState::canceled:
      return printer::SpoolState::canceled;
  }
  return printer::SpoolState::failed;
}

api::SpoolEntry to_api(const printer::SpoolEntry& entry) {
  api::SpoolEntry out;
  out.id = entry.id;
  out.job_id = entry.job_id;
  out.printer = entry.printer;
  out.state = to_api(entry.state);
  out.attempts = entry.attempts;
  out.last_error = entry.last_error;
  out.created_ms = entry.created_ms;
  out.updated_ms = entry.updated_ms;
  out.started_ms = entry.started_ms;
  out.finished_ms = entry.finished_ms;
  out.next_attempt_ms = entry.next_attempt_ms;
  out.cancel_requested = entry.cancel_requested;
  out.ticket = entry.ticket;
  return out;
}

api::PrinterModel to_api(const PrinterProfile& profile) {
  api::PrinterModel out;
  out.name = profile.name;
  out.description = profile.description;
  out.volume_x_mm = profile.volume.x_mm;
  out.volume_y_mm = profile.volume.y_mm;
  out.volume_z_mm = profile.volume.z_mm;
  out.layer_choices_mm = profile.layer_choices_mm;
  for (const OutputFormat format : profile.formats)
    out.formats.emplace_back(output_format_name(format));
  const PrintSpeed& speed = profile.speed;
  out.speed_unit = speed_unit_name(speed.unit);
  out.speed_slowest = speed.slowest;
  out.speed_nominal = speed.nominal;
  out.speed_fastest = speed.fastest;
  out.post_print_minutes = profile.post_print_minutes;
  return out;
}

api::PrinterStatus to_api(const printer::PrinterStatus& status) {
  api::PrinterStatus out;
  out.name = status.name;
  out.uri = status.uri;
  out.model = to_api(status.model);
  switch (status.state) {
    case printer::PrinterState::idle:
      out.state = api::PrinterState::idle;
      break;
    case printer::PrinterState::busy:
      out.state = api::PrinterState::busy;
      break;
    case printer::PrinterState::offline:
      out.state = api::PrinterState::offline;
      break;
  }
  out.last_error = status.last_error;
  out.queue_length = status.queue_length;
  return out;
}

}  // namespace countershade::server
