#include "server/jobs/client_paths.h"

#include <algorithm>
#include <cctype>
#include <string_view>
#include <system_error>
#include <vector>

namespace countershade::server {
namespace {

void replace_all(std::string& text, std::string_view from, std::string_view to) {
  if (from.empty()) return;
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
}

/// "<prefix>" followed by an extension ("ply", "drc") becomes `to`.
void replace_with_extension(std::string& text, std::string_view prefix, std::string_view to) {
  for (auto at = text.find(prefix); at != std::string::npos;
       at = text.find(prefix, at + to.size())) {
    auto end = at + prefix.size();
    while (end < text.size() && std::isalnum(static_cast<unsigned char>(text[end])) != 0) ++end;
    text.replace(at, end - at, to);
  }
}

/// The data dir as a message may spell it: as configured, absolute, and with links resolved.
/// Longest first, so that a longer spelling is replaced before a shorter one inside it.
std::vector<std::string> spellings(const std::filesystem::path& data_dir) {
  std::vector<std::string> roots;
  const auto add = [&](const std::filesystem::path& path) {
    auto text = path.lexically_normal().string();
    while (text.size() > 1 && text.back() == '/') text.pop_back();
    // "." or "a" would match inside ordinary words.
    if (text.size() >= 3 && std::find(roots.begin(), roots.end(), text) == roots.end()) {
      roots.push_back(std::move(text));
    }
  };
  std::error_code ec;
  add(data_dir);
  add(std::filesystem::absolute(data_dir, ec));
  const auto canonical = std::filesystem::weakly_canonical(data_dir, ec);
  if (!ec) add(canonical);
  std::sort(roots.begin(), roots.end(),
            [](const std::string& a, const std::string& b) { return a.size() > b.size(); });
  return roots;
}

}  // namespace

std::string hide_server_paths(std::string message, const ClientNames& names) {
  const std::string upload = names.upload_name.empty() ? "the upload" : names.upload_name;
  for (const auto& root : spellings(names.data_dir)) {
    if (!names.job_id.empty()) {
      replace_with_extension(message, root + "/jobs/" + names.job_id + "/input.", upload);
      replace_all(message, root + "/uploads/" + names.job_id + ".part", upload);
      // A bundle's files by their own names: "input/textures/a.jpg" is "textures/a.jpg".
      replace_all(message, root + "/uploads/" + names.job_id + ".files/", "");
      replace_all(message, root + "/jobs/" + names.job_id + "/input.unpacking/", "");
      replace_all(message, root + "/jobs/" + names.job_id + "/input/", "");
      replace_all(message, root + "/jobs/" + names.job_id + "/", "");
    }
    replace_all(message, root + "/", "");
    replace_all(message, root, "the data dir");
  }
  return message;
}

}  // namespace countershade::server
