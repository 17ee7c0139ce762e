// The settings' documentation cannot drift from the parser: deploy/config.md and the example
// config are checked against the keys and flags server/config.cpp really accepts, and the
// documented defaults against the built-in ones.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "server/config.h"

namespace fs = std::filesystem;
using countershade::server::apply_config_file;
using countershade::server::apply_config_json;
using countershade::server::config_from_command_line;
using countershade::server::ServerConfig;

namespace {

const fs::path kExample = COUNTERSHADE_EXAMPLE_CONFIG;
const fs::path kConfigDocs = kExample.parent_path() / "config.md";
const fs::path kParserSource = kExample.parent_path().parent_path() / "server" / "config.cpp";

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Every quoted string the parser compares `what` with (`key == "..."`, `flag == "..."`).
std::set<std::string> names_compared(const std::string& source, const std::string& what) {
  std::set<std::string> names;
  const std::regex pattern(what + R"re( == "([^"]+)")re");
  for (std::sregex_iterator it(source.begin(), source.end(), pattern), end; it != end; ++it) {
    names.insert((*it)[1]);
  }
  return names;
}

struct DocumentedKey {
  std::string name;
  std::string default_json;  // the Default cell's literal, empty for "none"
};

// The rows of the "## Keys" table: | `key` | type | `default` | allowed | meaning |
std::vector<DocumentedKey> documented_keys(const std::string& docs) {
  std::vector<DocumentedKey> keys;
  std::istringstream lines(docs.substr(docs.find("## Keys")));
  std::string line;
  bool in_table = false;
  while (std::getline(lines, line)) {
    if (line.starts_with("| `")) {
      in_table = true;
      std::vector<std::string> cells;
      std::stringstream row(line.substr(1));
      for (std::string cell; std::getline(row, cell, '|');) {
        const auto first = cell.find_first_not_of(' ');
        const auto last = cell.find_last_not_of(' ');
        cells.push_back(first == std::string::npos ? "" : cell.substr(first, last - first + 1));
      }
      if (cells.size() < 5) throw std::runtime_error("short table row: " + line);
      const auto unquote = [](const std::string& cell) {
        return cell.size() >= 2 && cell.front() == '`' && cell.back() == '`'
                   ? cell.substr(1, cell.size() - 2)
                   : std::string();
      };
      keys.push_back({unquote(cells[0]), unquote(cells[2])});
    } else if (in_table && !line.starts_with("|")) {
      break;
    }
  }
  return keys;
}

// Every setting, as text, to compare two configurations field by field.
std::string describe(const ServerConfig& c) {
  std::ostringstream out;
  out << c.listen_host << ":" << c.listen_port << " data_dir=" << c.data_dir
      << " www_dir=" << c.www_dir << " store=" << c.store
      << " role=" << countershade::server::to_string(c.role) << " lease=" << c.lease.count()
      << " heartbeat=" << c.heartbeat.count() << " workers=" << c.workers
      << " engine_threads=" << c.engine_threads << " io_threads=" << c.io_threads
      << " worker_nice=" << c.worker_nice << " queue_capacity=" << c.queue_capacity
      << " upload_limit_bytes=" << c.upload_limit_bytes
      << " request_body_limit_bytes=" << c.request_body_limit_bytes
      << " upload_file_limit=" << c.upload_file_limit << " zip_entry_limit=" << c.zip_entry_limit
      << " zip_unpacked_limit_bytes=" << c.zip_unpacked_limit_bytes
      << " zip_ratio_limit=" << c.zip_ratio_limit << " tokens=" << c.tokens.size()
      << " header_timeout=" << c.header_timeout.count()
      << " idle_timeout=" << c.idle_timeout.count()
      << " upload_stall_timeout=" << c.upload_stall_timeout.count()
      << " retry_after=" << c.retry_after.count() << " sse_heartbeat=" << c.sse_heartbeat.count()
      << " drain_timeout=" << c.drain_timeout.count() << " max_connections=" << c.max_connections
      << " header_limit_bytes=" << c.header_limit_bytes
      << " max_header_fields=" << c.max_header_fields
      << " retention_age=" << c.retention_age.count()
      << " retention_budget_bytes=" << c.retention_budget_bytes
      << " retention_interval=" << c.retention_interval.count()
      << " free_space_reserve_bytes=" << c.free_space_reserve_bytes
      << " auto_print_retry_initial=" << c.auto_print_retry_initial.count()
      << " auto_print_retry_max=" << c.auto_print_retry_max.count()
      << " spool_capacity=" << c.spool_capacity << " printers=" << c.printers.size();
  return out.str();
}

TEST(ConfigDocs, EveryKeyTheParserAcceptsIsDocumentedAndNoOther) {
  const auto parsed = names_compared(read_text(kParserSource), "key");
  ASSERT_GE(parsed.size(), 15u) << "the parser's keys were not found in " << kParserSource;
  std::set<std::string> documented;
  for (const auto& key : documented_keys(read_text(kConfigDocs))) {
    EXPECT_TRUE(documented.insert(key.name).second) << key.name << " is documented twice";
  }
  for (const auto& key : parsed) {
    EXPECT_TRUE(documented.contains(key)) << "'" << key << "' is missing from " << kConfigDocs;
  }
  for (const auto& key : documented) {
    EXPECT_TRUE(parsed.contains(key)) << "'" << key << "' is documented but not accepted";
  }
}

TEST(ConfigDocs, EveryFlagIsDocumented) {
  const auto flags = names_compared(read_text(kParserSource), "flag");
  ASSERT_GE(flags.size(), 5u);
  const auto docs = read_text(kConfigDocs);
  for (const auto& flag : flags) {
    EXPECT_NE(docs.find("| `" + flag), std::string::npos)
        << flag << " is missing from the flags table of " << kConfigDocs;
  }
}

TEST(ConfigDocs, DocumentedDefaultsAreTheBuiltInOnes) {
  nlohmann::json defaults = nlohmann::json::object();
  for (const auto& key : documented_keys(read_text(kConfigDocs))) {
    if (key.default_json.empty()) continue;  // "none": chosen at run time
    defaults[key.name] = nlohmann::json::parse(key.default_json);
  }
  ASSERT_GE(defaults.size(), 15u);
  ServerConfig from_docs;
  from_docs.workers = 7;  // a value the documented default must put back
  from_docs.upload_stall_timeout = std::chrono::seconds(1);
  apply_config_json(from_docs, defaults);
  EXPECT_EQ(describe(from_docs), describe(ServerConfig{}));
}

TEST(ConfigDocs, TheExampleLoadsAndExplainsEveryKey) {
  // Through the real command-line path, which also validates (tokens for the listen address).
  const std::string example = kExample.string();
  const char* argv[] = {"countershade-server", "--config", example.c_str()};
  ServerConfig config;
  ASSERT_NO_THROW(config = config_from_command_line(3, argv));
  EXPECT_EQ(config.data_dir, "/var/lib/countershade");  // the systemd unit's StateDirectory

  const auto json = nlohmann::json::parse(read_text(kExample));
  for (const auto& key : names_compared(read_text(kParserSource), "key")) {
    EXPECT_TRUE(json.contains("// " + key)) << "the example does not explain '" << key << "'";
  }
  const auto docs = read_text(kConfigDocs);
  for (const auto& [key, value] : json.items()) {
    if (key.starts_with("//")) continue;
    EXPECT_NE(docs.find("| `" + key + "` |"), std::string::npos) << key;
  }
}

}  // namespace
