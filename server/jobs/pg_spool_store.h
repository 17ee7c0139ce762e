#pragma once
// The printer spool's entries as rows of the PostgreSQL store (issue 17), so that every api
// node of one store sees one spool and any of them can take over a printer whose node died.
//
// One connection of its own holds both the entries' statements and the printers' advisory
// locks (pg_printer_locks.h): a claim (pending -> sending) succeeds only while this session
// holds the printer's lock, checked inside the claim's UPDATE, so a node whose session ended
// (killed, cut off, terminated by the server) cannot hand a new entry to a printer another node
// took over, not even before its spooler noticed. Every entry a node claims carries that node's
// name (`sender`); the outcome of an attempt is written only while the entry is still this
// node's sending one, so a late node cannot overwrite the new holder's attempt.
//
// Migrations: component "spool" in schema_versions, beside "jobs". Not thread-safe: the
// spooler calls it under its mutex.

#include <memory>
#include <string>

#include "printer/spool/spool_store.h"

namespace countershade::server {

/// Connects and migrates; throws pg::PgError when the store cannot be reached.
std::unique_ptr<printer::SpoolStore> open_pg_spool_store(const std::string& url);

}  // namespace countershade::server
