#include "server/config.h"

#include <fstream>
#include <set>

#include <boost/asio/ip/address.hpp>

#include "engine/base/errors.h"
#include "server/storage/pg_url.h"

namespace countershade::server {
namespace {

template <typename T>
T get_number(const nlohmann::json& value, const std::string& key, T min, T max) {
  if (!value.is_number_integer()) throw ConfigError(key + ": expected an integer");
  const auto number = value.get<std::int64_t>();
  if (number < static_cast<std::int64_t>(min) || number > static_cast<std::int64_t>(max)) {
    throw ConfigError(key + ": out of range " + std::to_string(min) + " .. " + std::to_string(max));
  }
  return static_cast<T>(number);
}

std::chrono::seconds get_seconds(const nlohmann::json& value, const std::string& key) {
  return std::chrono::seconds(get_number<std::int64_t>(value, key, 1, 24 * 3600));
}

std::string get_string(const nlohmann::json& value, const std::string& key) {
  if (!value.is_string()) throw ConfigError(key + ": expected a string");
  return value.get<std::string>();
}

int parse_int_flag(const std::string& flag, const std::string& text) {
  try {
    std::size_t used = 0;
    const int value = std::stoi(text, &used);
    if (used == text.size()) return value;
  } catch (const std::exception&) {
  }
  throw ConfigError(flag + ": expected an integer, got '" + text + "'");
}

std::vector<printer::PrinterConfig> parse_printers_setting(
    const nlohmann::json& value, const std::vector<PrinterProfile>& profiles) {
  try {
    return printer::parse_printers(value, profiles);
  } catch (const ParamError& e) {
    // ParamError's message already names the entry and field ("printers[1].uri").
    throw ConfigError(std::string(e.what()));
  }
}

}  // namespace

void parse_listen(const std::string& text, std::string& host, std::uint16_t& port) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) throw ConfigError("listen: expected HOST:PORT, got " + text);
  host = text.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  const auto port_number = parse_int_flag("listen", text.substr(colon + 1));
  if (port_number < 0 || port_number > 65535) throw ConfigError("listen: bad port in " + text);
  port = static_cast<std::uint16_t>(port_number);
  boost::system::error_code ec;
  boost::asio::ip::make_address(host, ec);
  if (ec && host != "localhost") throw ConfigError("listen: not an IP address: " + host);
}

bool is_loopback(const std::string& host) {
  if (host == "localhost") return true;
  boost::system::error_code ec;
  const auto address = boost::asio::ip::make_address(host, ec);
  return !ec && address.is_loopback();
}

void apply_config_json(ServerConfig& config, const nlohmann::json& json) {
  if (!json.is_object()) throw ConfigError("the config must be a JSON object");
  // The profiles first, whatever the keys' order, since the printers may name them.
  try {
    if (json.contains("profiles")) config.printer_profiles = printer::parse_profiles(json);
  } catch (const ParamError& e) {
    throw ConfigError(std::string(e.what()));
  }
  for (const auto& [key, value] : json.items()) {
    // Keys starting with "//" are comments (JSON has none).
    if (key.rfind("//", 0) == 0) continue;
    if (key == "listen") {
      parse_listen(get_string(value, key), config.listen_host, config.listen_port);
    } else if (key == "data_dir") {
      config.data_dir = get_string(value, key);
    } else if (key == "store") {
      config.store = get_string(value, key);
    } else if (key == "role") {
      config.role = role_from_string(get_string(value, key));
    } else if (key == "lease_seconds") {
      config.lease = get_seconds(value, key);
    } else if (key == "heartbeat_seconds") {
      config.heartbeat = get_seconds(value, key);
    } else if (key == "www_dir") {
      config.www_dir = get_string(value, key);
    } else if (key == "workers") {
      config.workers = get_number<int>(value, key, 1, 64);
    } else if (key == "engine_threads") {
      config.engine_threads = get_number<int>(value, key, 0, 1024);
    } else if (key == "worker_nice") {
      config.worker_nice = get_number<int>(value, key, 0, 19);
    } else if (key == "io_threads") {
      config.io_threads = get_number<int>(value, key, 1, 64);
    } else if (key == "queue_capacity") {
      config.queue_capacity = get_number<std::size_t>(value, key, 1, 1'000'000);
    } else if (key == "upload_limit_bytes") {
      config.upload_limit_bytes = get_number<std::uint64_t>(value, key, 1, 1ull << 40);
    } else if (key == "request_body_limit_bytes") {
      config.request_body_limit_bytes = get_number<std::size_t>(value, key, 1024, 1 << 24);
    } else if (key == "upload_file_limit") {
      config.upload_file_limit = get_number<std::size_t>(value, key, 1, 100'000);
    } else if (key == "zip_entry_limit") {
      config.zip_entry_limit = get_number<std::size_t>(value, key, 1, 1'000'000);
    } else if (key == "zip_unpacked_limit_bytes") {
      config.zip_unpacked_limit_bytes = get_number<std::uint64_t>(value, key, 1, 1ull << 42);
    } else if (key == "zip_ratio_limit") {
      config.zip_ratio_limit = get_number<std::uint64_t>(value, key, 1, 1'000'000);
    } else if (key == "tokens") {
      if (!value.is_array()) throw ConfigError("tokens: expected an array of strings");
      config.tokens.clear();
      for (const auto& token : value) {
        auto text = get_string(token, key);
        if (text.size() < 16) throw ConfigError("tokens: each token needs 16 characters or more");
        config.tokens.push_back(std::move(text));
      }
    } else if (key == "header_timeout_seconds") {
      config.header_timeout = get_seconds(value, key);
    } else if (key == "idle_timeout_seconds") {
      config.idle_timeout = get_seconds(value, key);
    } else if (key == "upload_stall_timeout_seconds") {
      config.upload_stall_timeout = get_seconds(value, key);
    } else if (key == "retry_after_seconds") {
      config.retry_after = get_seconds(value, key);
    } else if (key == "sse_heartbeat_seconds") {
      config.sse_heartbeat = get_seconds(value, key);
    } else if (key == "drain_seconds") {
      config.drain_timeout = std::chrono::seconds(get_number<int>(value, key, 0, 3600));
    } else if (key == "max_connections") {
      config.max_connections = get_number<std::size_t>(value, key, 1, 100'000);
    } else if (key == "header_limit_bytes") {
      config.header_limit_bytes = get_number<std::size_t>(value, key, 1024, 1 << 20);
    } else if (key == "max_header_fields") {
      config.max_header_fields = get_number<std::size_t>(value, key, 8, 10'000);
    } else if (key == "retention_days") {
      config.retention_age = std::chrono::days(get_number<int>(value, key, 0, 36'500));
    } else if (key == "retention_budget_bytes") {
      config.retention_budget_bytes = get_number<std::uint64_t>(value, key, 0, 1ull << 50);
    } else if (key == "retention_interval_seconds") {
      config.retention_interval = get_seconds(value, key);
    } else if (key == "free_space_reserve_bytes") {
      config.free_space_reserve_bytes = get_number<std::uint64_t>(value, key, 0, 1ull << 50);
    } else if (key == "auto_print_retry_initial_seconds") {
      config.auto_print_retry_initial = get_seconds(value, key);
    } else if (key == "auto_print_retry_max_seconds") {
      config.auto_print_retry_max = get_seconds(value, key);
    } else if (key == "spool_capacity") {
      config.spool_capacity = get_number<std::size_t>(value, key, 1, 1'000'000);
    } else if (key == "printers") {
      if (!value.is_array()) throw ConfigError("printers: expected an array");
      config.printers = parse_printers_setting(value, config.printer_profiles);
    } else if (key == "profiles") {
      continue;  // read above
    } else {
      throw ConfigError("unknown key '" + key + "'");
    }
  }
}

void apply_config_file(ServerConfig& config, const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw ConfigError(file.string() + ": cannot open");
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(file.string() + ": " + e.what());
  }
  try {
    apply_config_json(config, json);
  } catch (const ConfigError& e) {
    throw ConfigError(file.string() + ": " + e.what());
  }
}

ServerConfig config_from_command_line(int argc, const char* const argv[]) {
  ServerConfig config;
  std::vector<std::pair<std::string, std::string>> flags;
  for (int i = 1; i < argc; ++i) {
    std::string flag = argv[i];
    std::string value;
    if (const auto eq = flag.find('='); eq != std::string::npos) {
      value = flag.substr(eq + 1);
      flag = flag.substr(0, eq);
    } else {
      if (i + 1 >= argc) throw ConfigError(flag + ": needs a value");
      value = argv[++i];
    }
    flags.emplace_back(flag, value);
  }
  // The file comes first whatever the order on the command line, so flags override it.
  for (const auto& [flag, value] : flags) {
    if (flag == "--config") apply_config_file(config, value);
  }
  for (const auto& [flag, value] : flags) {
    if (flag == "--config") {
      continue;
    } else if (flag == "--listen") {
      parse_listen(value, config.listen_host, config.listen_port);
    } else if (flag == "--data-dir") {
      config.data_dir = value;
    } else if (flag == "--store") {
      config.store = value;
    } else if (flag == "--role") {
      config.role = role_from_string(value);
    } else if (flag == "--www-dir") {
      config.www_dir = value;
    } else if (flag == "--workers") {
      config.workers = parse_int_flag(flag, value);
    } else if (flag == "--token") {
      config.tokens.push_back(value);
    } else if (flag == "--printer") {
      // NAME=URI, repeatable; adds to (or replaces by name) the config file's printers.
      try {
        printer::merge_printers(config.printers, {printer::parse_printer_argument(value)});
      } catch (const ParamError& e) {
        throw ConfigError(std::string(e.what()));
      }
    } else {
      throw ConfigError("unknown flag " + flag +
                        " (use --config FILE --listen HOST:PORT --data-dir DIR --workers N "
                        "--www-dir DIR --store sqlite|URL --role all|api|worker)");
    }
  }
  validate(config);
  return config;
}

std::string_view to_string(ServerRole role) {
  switch (role) {
    case ServerRole::api:
      return "api";
    case ServerRole::worker:
      return "worker";
    case ServerRole::all:
      break;
  }
  return "all";
}

ServerRole role_from_string(const std::string& text) {
  for (const auto role : {ServerRole::all, ServerRole::api, ServerRole::worker}) {
    if (text == to_string(role)) return role;
  }
  throw ConfigError("role: expected all, api or worker, not \"" + text + "\"");
}

void check_store(const std::string& store) {
  if (store == "sqlite") return;
  if (!pg::is_postgresql_url(store)) {
    throw ConfigError("store: expected \"sqlite\" or a postgresql:// URL, not \"" +
                      pg::redact_url(store) + "\"");
  }
  if (const auto problem = pg::url_problem(store)) {
    throw ConfigError("store: " + pg::redact_url(store) + " is not a valid URL: " + *problem);
  }
}

void validate(const ServerConfig& config) {
  if (config.workers < 1) throw ConfigError("workers: at least 1");
  if (!is_loopback(config.listen_host) && config.tokens.empty()) {
    throw ConfigError("listen: " + config.listen_host +
                      " is not a loopback address, so API tokens are required (\"tokens\")");
  }
  for (const auto& token : config.tokens) {
    if (token.size() < 16) throw ConfigError("tokens: each token needs 16 characters or more");
  }
  check_store(config.store);
  if (config.role != ServerRole::all && config.store == "sqlite") {
    throw ConfigError("role: " + std::string(to_string(config.role)) +
                      " needs a store shared by nodes (store: a postgresql:// URL); the SQLite "
                      "store is one machine's, so only role all runs with it");
  }
  if (config.heartbeat >= config.lease) {
    throw ConfigError(
        "heartbeat_seconds: less than lease_seconds (a lease must outlive a few "
        "heartbeats)");
  }
  if (config.auto_print_retry_max < config.auto_print_retry_initial) {
    throw ConfigError("auto_print_retry_max_seconds: at least auto_print_retry_initial_seconds");
  }
}

}  // namespace countershade::server
