#include "server/storage/pg_connection.h"

#include <libpq-fe.h>
#include <poll.h>

#include <array>
#include <charconv>
#include <utility>
#include <vector>

namespace countershade::pg {
namespace {

// libpq's messages end with a newline (and may hold several lines); one line reads better in a
// log and in an exception's what().
std::string tidy(std::string message) {
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) {
    message.pop_back();
  }
  for (auto& c : message) {
    if (c == '\n' || c == '\t') c = ' ';
  }
  return message;
}

// The server hung up on this connection (it restarted, or its backend was terminated): the
// kernel has the server's FIN, though libpq learns of it only when a statement fails on it.
// POLLRDHUP is set with the FIN even while data (the server's farewell FATAL) waits unread.
bool server_hung_up(int socket) {
  if (socket < 0) return false;
  pollfd fd{.fd = socket, .events = POLLRDHUP, .revents = 0};
  return ::poll(&fd, 1, 0) == 1 && (fd.revents & (POLLRDHUP | POLLHUP | POLLERR)) != 0;
}

}  // namespace

Param::Param(double value) {
  std::array<char, 32> text{};
  const auto end = std::to_chars(text.data(), text.data() + text.size(), value).ptr;
  text_ = std::string(text.data(), end);
}

namespace {

/// Our defaults first and the caller's string (expanded as dbname) after: libpq keeps the last
/// value of a repeated keyword, so whatever the string sets wins.
pg_conn* connect_with_defaults(const std::string& conninfo) {
  constexpr std::array<std::pair<const char*, const char*>, 6> kDefaults = {{
      {"connect_timeout", "10"},
      {"keepalives", "1"},
      {"keepalives_idle", "10"},
      {"keepalives_interval", "5"},
      {"keepalives_count", "3"},
      {"tcp_user_timeout", "30000"},  // ms
  }};
  std::vector<const char*> keywords;
  std::vector<const char*> values;
  for (const auto& [keyword, value] : kDefaults) {
    keywords.push_back(keyword);
    values.push_back(value);
  }
  keywords.insert(keywords.end(), {"dbname", nullptr});
  values.insert(values.end(), {conninfo.c_str(), nullptr});
  return PQconnectdbParams(keywords.data(), values.data(), 1);
}

}  // namespace

Connection::Connection(const std::string& conninfo) : conn_(connect_with_defaults(conninfo)) {
  if (conn_ == nullptr) throw PgError("08001", "out of memory while connecting", "");
  if (PQstatus(conn_) != CONNECTION_OK) {
    std::string message = tidy(PQerrorMessage(conn_));
    PQfinish(conn_);
    conn_ = nullptr;
    throw PgError("08001", std::move(message), "");
  }
  set_session();
}

void Connection::set_session() {
  // Times are stored as integers (ms since the epoch); UTC only matters to now() in SQL.
  // NOTICEs ("relation already exists, skipping") would go to stderr: only warnings up.
  // Not through execute(): this runs inside the reconnect that execute() may make.
  constexpr const char* kSettings = "SET TIME ZONE 'UTC'; SET client_min_messages TO WARNING";
  PGresult* result = PQexec(conn_, kSettings);
  if (result == nullptr || PQresultStatus(result) != PGRES_COMMAND_OK) fail(result, kSettings);
  PQclear(result);
}

Connection::~Connection() {
  PQfinish(conn_);
}

Connection::Connection(Connection&& other) noexcept
    : conn_(std::exchange(other.conn_, nullptr)),
      guarded_transaction_(std::exchange(other.guarded_transaction_, false)) {}

Connection& Connection::operator=(Connection&& other) noexcept {
  if (this != &other) {
    PQfinish(conn_);
    conn_ = std::exchange(other.conn_, nullptr);
    guarded_transaction_ = std::exchange(other.guarded_transaction_, false);
  }
  return *this;
}

bool Connection::is_open() const {
  return conn_ != nullptr && PQstatus(conn_) == CONNECTION_OK;
}

std::optional<std::string> Connection::option(std::string_view keyword) const {
  if (conn_ == nullptr) return std::nullopt;
  PQconninfoOption* options = PQconninfo(conn_);
  std::optional<std::string> value;
  for (auto* option = options; option != nullptr && option->keyword != nullptr; ++option) {
    if (keyword == option->keyword && option->val != nullptr) value = option->val;
  }
  PQconninfoFree(options);
  return value;
}

bool Connection::in_transaction() const {
  const auto status = PQtransactionStatus(conn_);
  return status == PQTRANS_INTRANS || status == PQTRANS_INERROR || status == PQTRANS_ACTIVE;
}

bool Connection::transaction_failed() const {
  return PQtransactionStatus(conn_) == PQTRANS_INERROR;
}

int Connection::socket() const {
  return conn_ != nullptr ? PQsocket(conn_) : -1;
}

std::vector<Notification> Connection::take_notifications() {
  if (conn_ == nullptr) throw PgError("08003", "no connection (moved from)", "");
  // libpq's asynchronous notification interface: consume whatever input is waiting, then
  // drain the list PQnotifies keeps (each entry freed with PQfreemem, one allocation).
  if (PQconsumeInput(conn_) == 0) {
    throw PgError("08006", "connection lost while waiting: " + tidy(PQerrorMessage(conn_)), "");
  }
  std::vector<Notification> received;
  while (PGnotify* notify = PQnotifies(conn_)) {
    received.push_back({notify->relname, notify->extra != nullptr ? notify->extra : ""});
    PQfreemem(notify);
  }
  return received;
}

void Connection::reconnect_if_lost() {
  if (conn_ == nullptr) throw PgError("08003", "no connection (moved from)", "");
  if (PQstatus(conn_) == CONNECTION_OK) {
    // An idle connection the server hung up on would fail the next statement, a client's
    // upload after a database restart say, for no reason: nothing of it is lost, so it is
    // replaced first. One non-blocking poll per statement. Inside a transaction the failure
    // must reach the caller, as below.
    if (guarded_transaction_ || in_transaction() || !server_hung_up(PQsocket(conn_))) return;
  } else if (guarded_transaction_) {
    // The server rolled the transaction back when the connection went; running the rest of its
    // statements on a new connection would commit half of it.
    throw PgError("08006", "connection lost inside a transaction: " + tidy(PQerrorMessage(conn_)),
                  "");
  }
  PQreset(conn_);
  if (PQstatus(conn_) != CONNECTION_OK) {
    throw PgError("08006", "reconnect failed: " + tidy(PQerrorMessage(conn_)), "");
  }
  set_session();  // a new session: the old one's settings went with it
}

void Connection::fail(PGresult* result, std::string_view sql) {
  const char* state = result != nullptr ? PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
  // No SQLSTATE: the statement never got an answer from the server, i.e. the connection.
  std::string sqlstate = state != nullptr ? state : "08006";
  std::string message =
      tidy(result != nullptr ? PQresultErrorMessage(result) : PQerrorMessage(conn_));
  if (message.empty()) message = tidy(PQerrorMessage(conn_));
  PQclear(result);
  throw PgError(std::move(sqlstate), std::move(message), std::string(sql));
}

Result Connection::exec(std::string_view sql, std::initializer_list<Param> params) {
  reconnect_if_lost();
  const std::string text(sql);
  std::vector<const char*> values;
  values.reserve(params.size());
  for (const auto& param : params) values.push_back(param.c_str());
  PGresult* result = PQexecParams(conn_, text.c_str(), static_cast<int>(values.size()), nullptr,
                                  values.data(), nullptr, nullptr, 0);
  const auto status = result != nullptr ? PQresultStatus(result) : PGRES_FATAL_ERROR;
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) fail(result, sql);
  return Result(result);
}

void Connection::execute(std::string_view sql) {
  reconnect_if_lost();
  const std::string text(sql);
  PGresult* result = PQexec(conn_, text.c_str());
  const auto status = result != nullptr ? PQresultStatus(result) : PGRES_FATAL_ERROR;
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) fail(result, sql);
  PQclear(result);
}

}  // namespace countershade::pg
