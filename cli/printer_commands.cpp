// `countershade printers` and `countershade print`: the command line over printer/, the same
// spooler the server runs. Exit codes (cli/exit_code.h): ok, usage, bad_input for unreadable
// input (print file, config, report), other for anything else (the print failed, timed out or
// was canceled).
#include <unistd.h>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "cli/exit_code.h"
#include "engine/base/errors.h"
#include "printer/backends/usb_backend.h"
#include "printer/printer_config.h"
#include "printer/spool/spooler.h"

namespace countershade::cli {
namespace {

namespace fs = std::filesystem;
using printer::PrinterConfig;

// A config file that cannot be used is bad input, whatever the reason.
class BadConfig : public Error {
 public:
  using Error::Error;
};

struct PrinterFlags {
  std::vector<PrinterConfig> printers;
  std::vector<std::string> names;  // --printer NAME without a URI: the one to print to
};

// --config FILE and any number of --printer NAME=URI (command line wins by name).
PrinterFlags printer_flags(Arguments& a) {
  PrinterFlags flags;
  if (const auto config = a.value("--config")) {
    try {
      flags.printers = printer::load_printers_file(*config);
    } catch (const Error& e) {
      throw BadConfig(*config + ": " + e.what());
    }
  }
  std::vector<PrinterConfig> given;
  while (const auto p = a.value("--printer")) {
    if (p->find('=') == std::string::npos) {
      flags.names.push_back(*p);
    } else {
      given.push_back(printer::parse_printer_argument(*p));
    }
  }
  printer::merge_printers(flags.printers, std::move(given));
  return flags;
}

fs::path default_spool_db() {
  if (const char* state = std::getenv("XDG_STATE_HOME"); state != nullptr && *state != '\0') {
    return fs::path(state) / "countershade" / "spool.db";
  }
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    return fs::path(home) / ".local" / "state" / "countershade" / "spool.db";
  }
  return "countershade-spool.db";
}

// One line about a configured printer's reachability, without sending anything.
std::string probe(const PrinterConfig& p, const std::vector<printer::UsbPrinterInfo>& usb) {
  if (const auto* folder = std::get_if<printer::HotFolderUri>(&p.device)) {
    std::error_code ec;
    if (!fs::is_directory(folder->folder, ec)) return "offline (folder missing)";
    if (::access(folder->folder.c_str(), W_OK | X_OK) != 0) return "not writable";
    return "ready";
  }
  const auto& uri = std::get<printer::UsbUri>(p.device);
  for (const auto& device : usb) {
    if (printer::matches(uri, device)) return "connected (" + device.uri() + ")";
  }
  return "offline (not connected)";
}

std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out.push_back('\\');
    out.push_back(c);
  }
  return out + "\"";
}

// Connected USB printers, or why USB cannot be asked.
struct UsbDevices {
  std::vector<printer::UsbPrinterInfo> devices;
  std::string problem;
};

UsbDevices usb_devices() {
  UsbDevices usb;
  try {
    usb.devices = printer::list_usb_printers();
  } catch (const Error& e) {
    usb.problem = e.what();
  }
  return usb;
}

void print_printers_json(const std::vector<PrinterConfig>& printers, const UsbDevices& usb) {
  nlohmann::json out = {{"printers", nlohmann::json::array()},
                        {"usb_devices", nlohmann::json::array()}};
  for (const auto& p : printers) {
    out["printers"].push_back({{"name", p.name},
                               {"uri", p.uri},
                               {"model", p.model.name},
                               {"status", probe(p, usb.devices)}});
  }
  for (const auto& d : usb.devices) {
    out["usb_devices"].push_back({{"uri", d.uri()},
                                  {"description", d.description()},
                                  {"device_id", d.device_id_text},
                                  {"bus", d.bus},
                                  {"address", d.address},
                                  {"interface", d.interface_number},
                                  {"protocol", d.protocol}});
  }
  if (!usb.problem.empty()) out["usb_error"] = usb.problem;
  std::printf("%s\n", out.dump(2).c_str());
}

void print_printers_text(const std::vector<PrinterConfig>& printers, const UsbDevices& usb) {
  std::printf("configured printers:\n");
  if (printers.empty()) std::printf("  (none; use --config FILE or --printer NAME=URI)\n");
  for (const auto& p : printers) {
    std::printf("  %-16s %-40s %-5s %s\n", p.name.c_str(), p.uri.c_str(), p.model.name.c_str(),
                probe(p, usb.devices).c_str());
  }
  // The USB devices as a CUPS backend lists them: class, URI, make and model, info, device ID.
  std::printf("USB printer-class devices:\n");
  if (!usb.problem.empty()) std::printf("  (USB unavailable: %s)\n", usb.problem.c_str());
  if (usb.devices.empty() && usb.problem.empty()) std::printf("  (none)\n");
  for (const auto& d : usb.devices) {
    std::printf("  direct %s %s %s %s\n", d.uri().c_str(), quoted(d.description()).c_str(),
                quoted(d.description() + " (bus " + std::to_string(d.bus) + " device " +
                       std::to_string(d.address) + ")")
                    .c_str(),
                quoted(d.device_id_text).c_str());
  }
}

// What `print` was asked to do, from its flags and its one positional argument.
struct PrintRequest {
  PrinterFlags flags;
  std::string target;  // the printer's name
  fs::path file;
  std::optional<std::string> spool_db, job_id, report_path;
  double timeout_s = 600.0;
  bool no_wait = false;
};

// The printer to print to: the one named, or the only one configured.
std::string target_printer(const PrinterFlags& flags) {
  if (flags.names.size() == 1) return flags.names[0];
  if (flags.names.empty() && flags.printers.size() == 1) return flags.printers[0].name;
  throw UsageError("say which printer: --printer NAME (with --config FILE or --printer NAME=URI)");
}

// Throws BadConfig for an unusable config, UsageError for the rest.
PrintRequest print_request(Arguments& a) {
  PrintRequest request;
  request.spool_db = a.value("--spool-db");
  request.job_id = a.value("--job-id");
  request.report_path = a.value("--report");
  const auto timeout_flag = a.value("--timeout");
  request.no_wait = a.flag("--no-wait");
  request.flags = printer_flags(a);
  const auto files = a.positionals();
  if (files.size() != 1) throw UsageError("print takes exactly one RESULT file");
  request.target = target_printer(request.flags);
  if (timeout_flag) request.timeout_s = Arguments::to_number(*timeout_flag, "--timeout");
  if (request.timeout_s < 0) throw UsageError("--timeout must not be negative");
  request.file = files[0];
  return request;
}

bool readable_file(const fs::path& file) {
  std::error_code ec;
  return fs::is_regular_file(file, ec) && ::access(file.c_str(), R_OK) == 0;
}

// The enhance report the ticket is made from: an empty object without --report, nothing (and a
// message) when the file is not readable JSON.
std::optional<nlohmann::json> read_report(const std::optional<std::string>& path) {
  if (!path) return nlohmann::json::object();
  std::ifstream in(*path);
  nlohmann::json report = nlohmann::json::parse(in, nullptr, false);
  if (!in || report.is_discarded()) {
    std::fprintf(stderr, "countershade print: %s is not a readable JSON report\n", path->c_str());
    return std::nullopt;
  }
  return report;
}

// Puts the print in the spool with its ticket, for the target printer's model.
printer::SpoolEntry submit_print(printer::Spooler& spooler, const PrintRequest& request,
                                 const nlohmann::json& report) {
  const fs::path& file = request.file;
  const std::string job_id = request.job_id ? *request.job_id : file.stem().string();
  PrinterProfile model = default_profile();
  for (const auto& p : request.flags.printers) {
    if (p.name == request.target) model = p.model;
  }
  const auto ticket = printer::make_ticket(
      report.empty() ? printer::ticket_info(job_id, file.stem().string())
                     : printer::ticket_info_from_report(report_from_json(report), job_id,
                                                        file.stem().string()),
      model);
  return spooler.submit(job_id, request.target, file, ticket);
}

// Runs the spool until the entry is final or the timeout passes. Another process that already
// runs this spool (the server, another print command) sends the entry instead.
std::optional<printer::SpoolEntry> wait_for(printer::Spooler& spooler, std::int64_t entry_id,
                                            double timeout_s) {
  try {
    spooler.start();
  } catch (const printer::SpoolRefused& e) {
    std::printf("%s; it will send the entry\n", e.what());
  }
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long long>(timeout_s * 1000));
  auto done = spooler.wait(entry_id, deadline);
  spooler.stop();
  return done;
}

// Says how the entry ended; only a completed print is a success.
ExitCode print_outcome(const std::optional<printer::SpoolEntry>& done, std::int64_t entry_id,
                       double timeout_s) {
  if (!done) {
    std::fprintf(stderr, "countershade print: spool entry %lld vanished\n",
                 static_cast<long long>(entry_id));
    return ExitCode::other;
  }
  const std::string note = done->last_error.empty() ? "" : ": " + done->last_error;
  if (done->state == printer::SpoolState::completed) {
    std::printf("completed after %d attempt%s%s\n", done->attempts, done->attempts == 1 ? "" : "s",
                note.c_str());
    return ExitCode::ok;
  }
  if (!printer::is_final(done->state)) {
    std::fprintf(stderr,
                 "countershade print: still %s after %g s%s; the entry stays in the spool\n",
                 std::string(printer::state_name(done->state)).c_str(), timeout_s, note.c_str());
    return ExitCode::other;
  }
  std::fprintf(stderr, "countershade print: %s%s\n",
               std::string(printer::state_name(done->state)).c_str(), note.c_str());
  return ExitCode::other;
}

}  // namespace

int run_printers(Args args) {
  Arguments a(args);
  const bool json = a.flag("--json");
  PrinterFlags flags;
  try {
    flags = printer_flags(a);
  } catch (const BadConfig& e) {
    std::fprintf(stderr, "countershade printers: %s\n", e.what());
    return to_int(ExitCode::bad_input);
  }
  if (!flags.names.empty()) throw UsageError("--printer takes NAME=URI here");
  if (!a.positionals().empty()) throw UsageError("printers takes no file arguments");

  const UsbDevices usb = usb_devices();
  if (json) {
    print_printers_json(flags.printers, usb);
  } else {
    print_printers_text(flags.printers, usb);
  }
  return to_int(ExitCode::ok);
}

int run_print(Args args) {
  Arguments a(args);
  PrintRequest request;
  try {
    request = print_request(a);
  } catch (const BadConfig& e) {
    std::fprintf(stderr, "countershade print: %s\n", e.what());
    return to_int(ExitCode::bad_input);
  }
  if (!readable_file(request.file)) {
    std::fprintf(stderr, "countershade print: cannot read %s\n", request.file.c_str());
    return to_int(ExitCode::bad_input);
  }
  const auto report = read_report(request.report_path);
  if (!report) return to_int(ExitCode::bad_input);

  printer::SpoolerOptions options;
  options.database = request.spool_db ? fs::path(*request.spool_db) : default_spool_db();
  if (options.database.has_parent_path()) fs::create_directories(options.database.parent_path());
  printer::Spooler spooler(request.flags.printers, options);
  const auto entry = submit_print(spooler, request, *report);
  std::printf("spool entry %lld: %s to %s (%s)\n", static_cast<long long>(entry.id),
              request.file.filename().c_str(), request.target.c_str(), options.database.c_str());
  if (request.no_wait) return to_int(ExitCode::ok);
  return to_int(
      print_outcome(wait_for(spooler, entry.id, request.timeout_s), entry.id, request.timeout_s));
}

}  // namespace countershade::cli
