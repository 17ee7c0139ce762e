#pragma once
// One PGresult, owned: the rows of a query in libpq's text format, read with typed accessors.
// Row and column indexes are 0-based, as in libpq.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

struct pg_result;

namespace countershade::pg {

class Result {
 public:
  explicit Result(pg_result* result) : result_(result) {}
  ~Result();
  Result(Result&& other) noexcept;
  Result& operator=(Result&& other) noexcept;
  Result(const Result&) = delete;
  Result& operator=(const Result&) = delete;

  int rows() const;
  /// Rows an INSERT, UPDATE or DELETE changed (0 for other commands).
  int affected_rows() const;
  bool is_null(int row, int column) const;
  /// Valid while the Result lives; empty for NULL.
  std::string_view text_view(int row, int column) const;
  std::string text(int row, int column) const { return std::string(text_view(row, column)); }
  /// A bigint, integer or boolean column ('t' reads 1, 'f' reads 0); 0 for NULL.
  std::int64_t int64(int row, int column) const;
  std::optional<std::int64_t> optional_int64(int row, int column) const;
  /// A double precision column; 0 for NULL.
  double real(int row, int column) const;
  std::optional<std::string> optional_text(int row, int column) const;
  bool boolean(int row, int column) const { return text_view(row, column) == "t"; }

 private:
  pg_result* result_ = nullptr;
};

/// Row r of a result, read column by column: what the stores' row mappings
/// (job_from_columns, spool_entry_from_columns) take.
struct ResultRow {
  const Result& rows;
  int r;
  std::string text(int c) const { return rows.text(r, c); }
  std::string_view text_view(int c) const { return rows.text_view(r, c); }
  std::int64_t int64(int c) const { return rows.int64(r, c); }
  std::optional<std::int64_t> optional_int64(int c) const { return rows.optional_int64(r, c); }
  double real(int c) const { return rows.real(r, c); }
  bool is_null(int c) const { return rows.is_null(r, c); }
  bool boolean(int c) const { return rows.boolean(r, c); }
};

}  // namespace countershade::pg
