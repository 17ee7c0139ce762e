#include "server/storage/pg_error.h"

#include <utility>

namespace countershade::pg {
namespace {

std::string describe(const std::string& sqlstate, const std::string& message,
                     const std::string& sql) {
  std::string text = "postgresql: " + message + " (SQLSTATE " + sqlstate + ")";
  if (!sql.empty()) text += " in: " + sql;
  return text;
}

}  // namespace

PgError::PgError(std::string sqlstate, std::string message, std::string sql)
    : Error(describe(sqlstate, message, sql)),
      sqlstate_(std::move(sqlstate)),
      message_(std::move(message)),
      sql_(std::move(sql)) {}

}  // namespace countershade::pg
