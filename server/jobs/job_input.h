#pragma once
// Where a job's input lives in its folder (jobs/<id>/), so that every reader of it (the run,
// the removal of a failed run's outputs, a restart) finds the same file:
// - one file, `input.<format>` (a single upload, and every job from before bundles);
// - a bundle (several files, or a ZIP's contents): the folder `input/` with the files under
//   their own names and relative paths (an OBJ's MTL and images, a glTF's .bin), and
//   `input.main`, one line: the main file's path inside `input/`. It is written after the
//   folder is in place and before the job's row, so a job in the store always has both.

#include <filesystem>
#include <string>

namespace countershade::server {

/// The main file of a job's input: input/<main> for a bundle, else input.<format>.
std::filesystem::path job_input_path(const std::filesystem::path& job_dir,
                                     const std::string& format);

/// True for what belongs to the input (input.<format>, input/, input.main): kept when a failed
/// run's outputs are removed.
bool is_job_input(const std::filesystem::path& job_dir, const std::filesystem::path& entry);

/// Moves a complete bundle folder (on the same file system) into job_dir as its input, names
/// its main file (relative to the folder, '/'-separated) and makes both durable.
void store_bundle_input(const std::filesystem::path& folder, const std::string& main,
                        const std::filesystem::path& job_dir);

/// The folder a bundle is unpacked into before store_bundle_input moves it (the job's own).
std::filesystem::path bundle_staging_dir(const std::filesystem::path& job_dir);

}  // namespace countershade::server
