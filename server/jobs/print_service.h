#pragma once
// The server's side of printing: the spooler (printer/spool/spooler.h) on the data dir's database
// (its own table beside the jobs; on a PostgreSQL store its rows, pg_spool_store.h) with the
// configured printers, and what jobs need from it:
// the "print" request a job's params may carry, and the hand-over of a succeeded job's VRML
// with the job ticket made from its report.
//
// Auto-print is exactly-once across a crash because the job store remembers which spool entry
// a job's print request became (JobStore::set_print_entry): a succeeded job with a request and
// no entry is spooled at the next start, after looking for an entry of the same job on the same
// printer that the crash kept from being recorded.

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/build.h"
#include "api/job.h"
#include "api/spool_entry.h"
#include "printer/printer_config.h"
#include "printer/spool/spooler.h"

namespace countershade::server {

/// The "print" member of a job's params: {"printer": NAME}.
struct PrintRequest {
  std::string printer;
};

class PrintService {
 public:
  /// on_job_change(job_id) runs after every state change of one of a job's spool entries, on
  /// the spooler's threads; it must be short and must not call back into the spooler.
  /// spool_capacity: entries pending or sending, over all printers, before submit() refuses.
  /// store: where the entries are kept (a shared store, pg_spool_store.h); nullptr for the
  /// SQLite `database`.
  PrintService(std::vector<printer::PrinterConfig> printers, const std::filesystem::path& database,
               std::shared_ptr<printer::SpoolStore> store, std::size_t spool_capacity,
               std::function<void(const std::string& job_id)> on_job_change);

  /// Puts entries a crash left sending back to pending and starts one worker per printer.
  /// Throws SpoolRefused when another process runs a spooler on the same data dir.
  void start();
  /// Running sends stop at a safe point and stay pending, to be sent after the next start.
  void stop();

  /// Takes "print" out of `params` (the engine rejects keys it does not know) and checks it.
  /// Throws ServiceError bad_params naming "print" or "print.printer", or unknown_printer.
  std::optional<PrintRequest> take_print_request(nlohmann::json& params) const;
  /// Throws ServiceError unknown_printer naming `field` when no printer has this name.
  void require_printer(const std::string& name, const std::string& field) const;

  /// Throws ServiceError bad_params ("printer") when the job was prepared for another printer
  /// profile than this printer's (sized and estimated for one, a part may not fit another).
  void check_prepared_for(const api::Job& job, const std::string& printer) const;
  /// Spools a succeeded job's print file with the ticket from its report; an active entry of
  /// the same job on the same printer (with Resubmit::once, its newest entry in any state) is
  /// returned instead of a second one. Throws ServiceError (unknown_printer; spool_unavailable
  /// when the spool is full or stopping).
  printer::SpoolEntry submit(
      const api::Job& job, const std::string& printer, const std::filesystem::path& print_file,
      printer::Spooler::Resubmit resubmit = printer::Spooler::Resubmit::merge_active);
  /// Spools a planned build's VRML as one print, its ticket listing the parts' job ids; the
  /// spool entry's job_id is the build's. Throws like submit().
  printer::SpoolEntry submit_build(const api::Build& build, const std::string& printer,
                                   const std::filesystem::path& print_file);
  /// The newest entry of a job (on one printer), if any.
  std::optional<printer::SpoolEntry> newest_entry(
      const std::string& job_id, const std::optional<std::string>& printer = std::nullopt) const;

  printer::Spooler& spooler() { return spooler_; }
  const std::vector<printer::PrinterConfig>& printers() const { return printers_; }

 private:
  const printer::PrinterConfig* find(const std::string& name) const;

  std::vector<printer::PrinterConfig> printers_;
  printer::Spooler spooler_;
};

/// The spool as the API shows it (api/spool_entry.h); the states map one to one.
api::SpoolState to_api(printer::SpoolState state);
printer::SpoolState from_api(api::SpoolState state);
api::SpoolEntry to_api(const printer::SpoolEntry& entry);
api::PrinterStatus to_api(const printer::PrinterStatus& status);
/// A printer profile as the API shows it (api/printer_model.h).
api::PrinterModel to_api(const PrinterProfile& profile);

}  // namespace countershade::server
