// `countershade printers` and `countershade print`: the command line over printer/, the same
// spooler the server runs. Exit codes: 0 done, 2 usage, 3 unreadable input (print file, config,
// report), 1 anything else (the print failed, timed out or was canceled).
#include <unistd.h>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "engine/base/errors.h"
#include "printer/backends/usb_backend.h"
#include "printer/printer_config.h"
#include "printer/spool/spooler.h"

namespace countershade::cli {
namespace {

namespace fs = std::filesystem;
using printer::PrinterConfig;

// A config file that cannot be used is bad input (exit 3), whatever the reason.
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

}  // namespace

int run_printers(Args args) {
  Arguments a(args);
  const bool json = a.flag("--json");
  PrinterFlags flags;
  try {
    flags = printer_flags(a);
  } catch (const BadConfig& e) {
    std::fprintf(stderr, "countershade printers: %s\n", e.what());
    return 3;
  }
  if (!flags.names.empty()) throw UsageError("--printer takes NAME=URI here");
  if (!a.positionals().empty()) throw UsageError("printers takes no file arguments");

  std::vector<printer::UsbPrinterInfo> usb;
  std::string usb_problem;
  try {
    usb = printer::list_usb_printers();
  } catch (const Error& e) {
    usb_problem = e.what();
  }

  if (json) {
    nlohmann::json out = {{"printers", nlohmann::json::array()},
                          {"usb_devices", nlohmann::json::array()}};
    for (const auto& p : flags.printers) {
      out["printers"].push_back(
          {{"name", p.name}, {"uri", p.uri}, {"model", p.model.name}, {"status", probe(p, usb)}});
    }
    for (const auto& d : usb) {
      out["usb_devices"].push_back({{"uri", d.uri()},
                                    {"description", d.description()},
                                    {"device_id", d.device_id_text},
                                    {"bus", d.bus},
                                    {"address", d.address},
                                    {"interface", d.interface_number},
                                    {"protocol", d.protocol}});
    }
    if (!usb_problem.empty()) out["usb_error"] = usb_problem;
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  }

  std::printf("configured printers:\n");
  if (flags.printers.empty()) std::printf("  (none; use --config FILE or --printer NAME=URI)\n");
  for (const auto& p : flags.printers) {
    std::printf("  %-16s %-40s %-5s %s\n", p.name.c_str(), p.uri.c_str(), p.model.name.c_str(),
                probe(p, usb).c_str());
  }
  // The USB devices as a CUPS backend lists them: class, URI, make and model, info, device ID.
  std::printf("USB printer-class devices:\n");
  if (!usb_problem.empty()) std::printf("  (USB unavailable: %s)\n", usb_problem.c_str());
  if (usb.empty() && usb_problem.empty()) std::printf("  (none)\n");
  for (const auto& d : usb) {
    std::printf("  direct %s %s %s %s\n", d.uri().c_str(), quoted(d.description()).c_str(),
                quoted(d.description() + " (bus " + std::to_string(d.bus) + " device " +
                       std::to_string(d.address) + ")")
                    .c_str(),
                quoted(d.device_id_text).c_str());
  }
  return 0;
}

int run_print(Args args) {
  Arguments a(args);
  const auto spool_db = a.value("--spool-db");
  const auto job_id_flag = a.value("--job-id");
  const auto report_flag = a.value("--report");
  const auto timeout_flag = a.value("--timeout");
  const bool no_wait = a.flag("--no-wait");
  PrinterFlags flags;
  try {
    flags = printer_flags(a);
  } catch (const BadConfig& e) {
    std::fprintf(stderr, "countershade print: %s\n", e.what());
    return 3;
  }
  const auto files = a.positionals();
  if (files.size() != 1) throw UsageError("print takes exactly one RESULT file");
  std::string target;
  if (flags.names.size() == 1) {
    target = flags.names[0];
  } else if (flags.names.empty() && flags.printers.size() == 1) {
    target = flags.printers[0].name;
  } else {
    throw UsageError(
        "say which printer: --printer NAME (with --config FILE or --printer NAME=URI)");
  }
  const double timeout_s = timeout_flag ? Arguments::to_number(*timeout_flag, "--timeout") : 600.0;
  if (timeout_s < 0) throw UsageError("--timeout must not be negative");

  const fs::path file = files[0];
  std::error_code ec;
  if (!fs::is_regular_file(file, ec) || ::access(file.c_str(), R_OK) != 0) {
    std::fprintf(stderr, "countershade print: cannot read %s\n", file.c_str());
    return 3;
  }
  nlohmann::json report = nlohmann::json::object();
  if (report_flag) {
    std::ifstream in(*report_flag);
    report = nlohmann::json::parse(in, nullptr, false);
    if (!in || report.is_discarded()) {
      std::fprintf(stderr, "countershade print: %s is not a readable JSON report\n",
                   report_flag->c_str());
      return 3;
    }
  }

  printer::SpoolerOptions options;
  options.database = spool_db ? fs::path(*spool_db) : default_spool_db();
  if (options.database.has_parent_path()) fs::create_directories(options.database.parent_path());
  const std::string job_id = job_id_flag ? *job_id_flag : file.stem().string();
  PrinterModel model = z450();
  for (const auto& p : flags.printers) {
    if (p.name == target) model = p.model;
  }
  printer::Spooler spooler(flags.printers, options);
  const auto ticket = printer::make_ticket(
      printer::ticket_info_from_report(report, job_id, file.stem().string()), model);
  const auto entry = spooler.submit(job_id, target, file, ticket);
  std::printf("spool entry %lld: %s to %s (%s)\n", static_cast<long long>(entry.id),
              file.filename().c_str(), target.c_str(), options.database.c_str());
  if (no_wait) return 0;
  try {
    spooler.start();
  } catch (const printer::SpoolRefused& e) {
    // The server (or another print command) runs this spool: it will send the entry.
    std::printf("%s; it will send the entry\n", e.what());
  }
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long long>(timeout_s * 1000));
  const auto done = spooler.wait(entry.id, deadline);
  spooler.stop();
  if (!done) {
    std::fprintf(stderr, "countershade print: spool entry %lld vanished\n",
                 static_cast<long long>(entry.id));
    return 1;
  }
  const std::string note = done->last_error.empty() ? "" : ": " + done->last_error;
  if (done->state == printer::SpoolState::completed) {
    std::printf("completed after %d attempt%s%s\n", done->attempts, done->attempts == 1 ? "" : "s",
                note.c_str());
    return 0;
  }
  if (!printer::is_final(done->state)) {
    std::fprintf(stderr,
                 "countershade print: still %s after %g s%s; the entry stays in the spool\n",
                 std::string(printer::state_name(done->state)).c_str(), timeout_s, note.c_str());
    return 1;
  }
  std::fprintf(stderr, "countershade print: %s%s\n",
               std::string(printer::state_name(done->state)).c_str(), note.c_str());
  return 1;
}

}  // namespace countershade::cli
