#pragma once
// A backend does one thing: send one print to one device, and say what that meant. It never
// retries on its own; the Spooler owns retries, backoff and limits (as CUPS's scheduler does with
// its backends' exit codes). Backends are called from one worker thread per printer.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <stop_token>
#include <string>

#include "printer/printer_config.h"

namespace countershade::printer {

enum class SendStatus {
  ok,        // the device (or its hot folder's consumer) has the whole print
  retry,     // not this time, nothing was lost: offline, busy, out of paper, unplugged mid-job
  failed,    // will not work by trying again: rejected, unreadable print file, disk full
  canceled,  // the stop token fired and the attempt was abandoned at a safe point
};

struct SendOutcome {
  SendStatus status = SendStatus::ok;
  std::string message;   // for the user and the spool entry's last_error; empty on a clean ok
  bool offline = false;  // with retry: the printer is not reachable (vs. busy)

  static SendOutcome ok(std::string note = {}) { return {SendStatus::ok, std::move(note), false}; }
  static SendOutcome retry(std::string why, bool offline = false) {
    return {SendStatus::retry, std::move(why), offline};
  }
  static SendOutcome failed(std::string why) { return {SendStatus::failed, std::move(why), false}; }
  static SendOutcome canceled(std::string why = "canceled") {
    return {SendStatus::canceled, std::move(why), false};
  }
};

struct SendRequest {
  std::int64_t entry_id = 0;
  std::string job_id;
  std::filesystem::path print_file;
  nlohmann::json ticket;  // the job ticket (see Spooler::submit)
  int attempt = 1;        // 1 for the first try; a resend after a restart counts on
  /// An earlier attempt reached the hand-over (its files were complete and about to be renamed
  /// into place) but its outcome was never recorded: the process died around the rename.
  bool handover_started = false;
  /// The backend calls this just before the hand-over (the hot folder's rename); the spooler
  /// persists it before returning, so that a restart can tell "never renamed" (the hidden
  /// temporary is still there) from "renamed and already taken" (nothing is there) and neither
  /// loses nor doubles the print.
  std::function<void()> on_handover;
};

class Backend {
 public:
  virtual ~Backend() = default;
  /// Must not throw (a throw is still caught and recorded as failed by the spooler).
  virtual SendOutcome send(const SendRequest& request, std::stop_token stop) = 0;
};

/// The backend for a printer's device URI (hot folder or USB).
std::unique_ptr<Backend> make_backend(const PrinterConfig& printer);

}  // namespace countershade::printer
