#pragma once
// Schema versions per component in PostgreSQL, as engine/base/sqlite_database.h keeps them for
// SQLite: a table schema_versions(component, version) and a list of steps per component; steps
// v.. are applied to a component at version v, each in one transaction with its version bump.
//
// Several nodes may start at once on one database: each step's transaction first takes a
// transaction-scoped advisory lock, so one node migrates while the others wait, then find the
// version already bumped.

#include <span>
#include <string_view>

#include "server/storage/pg_connection.h"

namespace countershade::pg {

/// Returns the component's version after migrating. Throws PgError when the database is at a
/// newer version than the steps know (a downgrade), naming both.
int apply_migrations(Connection& connection, std::string_view component,
                     std::span<const std::string_view> steps);

}  // namespace countershade::pg
