#pragma once
// An attempt's own folder inside its job's or build's folder (attempt-N, N the attempt's
// fencing number), for results that may only be shown once the attempt's commit is accepted.
// Nodes that share a data dir may run two attempts of one job or build at once (one of them
// late: it lost its lease or its lock); each writes only under its own name, and the one whose
// fenced commit the store accepts promotes its files, with the row locked, so a late attempt
// can neither overwrite nor delete what a newer one showed.

#include <cstdint>
#include <filesystem>

namespace countershade::server {

/// owner_dir/attempt-N.
std::filesystem::path attempt_dir(const std::filesystem::path& owner_dir, std::int64_t attempt);

/// Removes the attempt folders in owner_dir other than `keep`: those a node that died (or lost
/// its lease) left. One still being written by a late attempt makes it fail, which could not
/// commit anyway.
void remove_earlier_attempts(const std::filesystem::path& owner_dir,
                             const std::filesystem::path& keep);

/// Moves the attempt's files into its owner's folder, one rename each (a folder such as
/// previews/ replaces the one there), syncs the folder, and removes the empty attempt folder.
/// Call it with the owner's row locked by the fenced commit. Nothing to do when the folder is
/// gone: an earlier try of the same commit, whose answer the connection lost, promoted it.
void promote_attempt(const std::filesystem::path& attempt_dir);

}  // namespace countershade::server
