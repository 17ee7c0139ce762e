#pragma once
// Messages leave the server without its own file paths. Engine errors name the file they were
// given ("/var/lib/countershade/jobs/<id>/input.ply: byte 205: ..."): that is the data dir's
// layout, handed to any client, and of no use to a lab user who uploaded laurana.ply. Every
// message for a client (an error answer, a failed job's error, its events) passes through here.

#include <filesystem>
#include <string>

namespace countershade::server {

/// What a message's paths become for a client.
struct ClientNames {
  std::filesystem::path data_dir;
  std::string job_id;       // empty: a message about no job in particular
  std::string upload_name;  // the file name the client uploaded the job's input as
};

/// The message with every path under the data dir replaced: the job's input (and its upload
/// while received) by the upload's name, the job's other files by their own names, any other
/// file by its path within the data dir, and the data dir itself by "the data dir".
std::string hide_server_paths(std::string message, const ClientNames& names);

}  // namespace countershade::server
