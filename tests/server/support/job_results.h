#pragma once
// Checks of a succeeded job's results as a client sees them, for the tests that kill or cut
// off nodes while jobs run (issue 17): the files are whole, and they are the committing
// attempt's, not an earlier or a late attempt's.

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace countershade::testing {

/// What is wrong with the results that `port` serves for a succeeded job, "" when nothing:
/// result.ply reads back as a mesh with the report's vertex and triangle counts, result.wrl
/// ends with its closing brace, and report.json is `committed_report`, the report the
/// committing attempt wrote into the store's row (its seconds per stage differ from run to
/// run, so another attempt's file does not match). `scratch` is a temporary folder.
std::string result_problem(std::uint16_t port, const std::string& id,
                           const nlohmann::json& committed_report, const std::string& scratch);

}  // namespace countershade::testing
