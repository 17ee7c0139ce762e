#pragma once
// A PostgreSQL array literal of text values, for a parameter such as "id = ANY($1::text[])":
// one round trip for a list of any length, instead of a statement per element.

#include <string>
#include <vector>

namespace countershade::pg {

/// {"a","b"}: every element double-quoted, its quotes and backslashes escaped, so that no value
/// (an empty one, one with a comma or a brace) is read as anything but itself.
std::string text_array(const std::vector<std::string>& values);

}  // namespace countershade::pg
