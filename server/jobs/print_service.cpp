#include "server/jobs/print_service.h"

#include "engine/base/errors.h"
#include "printer/spool/job_ticket.h"
#include "server/http/api_error.h"
#include "server/log.h"

namespace countershade::server {
namespace {

namespace http = boost::beast::http;

ApiError bad_print(const std::string& field, const std::string& message) {
  return ApiError(http::status::bad_request, "bad_params", message, field);
}

printer::SpoolerOptions spooler_options(const std::filesystem::path& database,
                                        std::function<void(const std::string&)> on_job_change) {
  printer::SpoolerOptions options;
  options.database = database;
  options.on_change = [notify = std::move(on_job_change)](const printer::SpoolEntry& entry) {
    log_spool_change(entry);  // one line per print event of the job
    if (notify) notify(entry.job_id);
  };
  return options;
}

}  // namespace

PrintService::PrintService(std::vector<printer::PrinterConfig> printers,
                           const std::filesystem::path& database,
                           std::function<void(const std::string& job_id)> on_job_change)
    : printers_(printers),
      spooler_(std::move(printers), spooler_options(database, on_job_change)) {}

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
  throw ApiError(http::status::bad_request, "unknown_printer",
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

printer::SpoolEntry PrintService::submit(const api::Job& job, const std::string& printer,
                                         const std::filesystem::path& print_file) {
  require_printer(printer, "printer");
  const auto ticket = printer::make_ticket(
      printer::ticket_info_from_report(job.report, job.id, job.filename), find(printer)->model);
  try {
    return spooler_.submit(job.id, printer, print_file, ticket);
  } catch (...) {
    throw_as_spool_api_error(std::current_exception());
  }
}

std::optional<printer::SpoolEntry> PrintService::newest_entry(
    const std::string& job_id, std::optional<std::string> printer) const {
  auto entries = spooler_.list(std::move(printer), job_id, 1);
  if (entries.empty()) return std::nullopt;
  return std::move(entries.front());
}

void throw_as_spool_api_error(std::exception_ptr error) {
  try {
    std::rethrow_exception(error);
  } catch (const printer::SpoolNotFound& e) {
    throw ApiError(http::status::not_found, "not_found", e.what());
  } catch (const printer::SpoolConflict& e) {
    throw ApiError(http::status::conflict, "wrong_state", e.what());
  } catch (const printer::SpoolRefused& e) {
    throw ApiError(http::status::service_unavailable, "spool_unavailable", e.what());
  } catch (const ParamError& e) {
    throw ApiError(http::status::bad_request, "bad_params", e.what(), e.key());
  }
}

}  // namespace countershade::server
