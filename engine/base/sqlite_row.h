#pragma once
// The current row of a sqlite::Statement, read column by column: the shape the stores' row
// mappings (job_from_columns, spool_entry_from_columns) take, as pg::ResultRow is for
// PostgreSQL's results. Kept out of sqlite_database.h, which more files include than need it.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "engine/base/sqlite_database.h"

namespace countershade::sqlite {

/// A view of the statement's current row: valid until its next step(), reset() or destruction,
/// as the text_view it hands out. Column indexes are 0-based; boolean is an integer column's
/// "not 0".
struct StatementRow {
  const Statement& statement;
  std::string text(int c) const { return statement.column_text(c); }
  std::string_view text_view(int c) const { return statement.column_text_view(c); }
  std::int64_t int64(int c) const { return statement.column_int64(c); }
  std::optional<std::int64_t> optional_int64(int c) const {
    return statement.column_optional_int64(c);
  }
  bool is_null(int c) const { return statement.is_null(c); }
  bool boolean(int c) const { return statement.column_int(c) != 0; }
};

}  // namespace countershade::sqlite
