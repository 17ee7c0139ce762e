#include "server/storage/pg_result.h"

#include <libpq-fe.h>

#include <charconv>
#include <utility>

namespace countershade::pg {

Result::~Result() {
  PQclear(result_);
}

Result::Result(Result&& other) noexcept : result_(std::exchange(other.result_, nullptr)) {}

Result& Result::operator=(Result&& other) noexcept {
  if (this != &other) {
    PQclear(result_);
    result_ = std::exchange(other.result_, nullptr);
  }
  return *this;
}

int Result::rows() const {
  return PQntuples(result_);
}

int Result::affected_rows() const {
  // PQcmdTuples answers "" for commands without a row count.
  const std::string_view count = PQcmdTuples(result_);
  int rows = 0;
  std::from_chars(count.data(), count.data() + count.size(), rows);
  return rows;
}

bool Result::is_null(int row, int column) const {
  return PQgetisnull(result_, row, column) == 1;
}

std::string_view Result::text_view(int row, int column) const {
  if (is_null(row, column)) return {};
  return {PQgetvalue(result_, row, column),
          static_cast<std::size_t>(PQgetlength(result_, row, column))};
}

std::int64_t Result::int64(int row, int column) const {
  const auto text = text_view(row, column);
  if (text == "t") return 1;
  std::int64_t value = 0;
  std::from_chars(text.data(), text.data() + text.size(), value);
  return value;
}

std::optional<std::int64_t> Result::optional_int64(int row, int column) const {
  if (is_null(row, column)) return std::nullopt;
  return int64(row, column);
}

double Result::real(int row, int column) const {
  // PostgreSQL prints doubles in their shortest exact form (extra_float_digits 1, the default
  // since 12), which from_chars reads back to the same bits.
  const auto text = text_view(row, column);
  double value = 0;
  std::from_chars(text.data(), text.data() + text.size(), value);
  return value;
}

std::optional<std::string> Result::optional_text(int row, int column) const {
  if (is_null(row, column)) return std::nullopt;
  return text(row, column);
}

}  // namespace countershade::pg
