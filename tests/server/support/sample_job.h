#pragma once
// A small queued job as the store tests insert it: a fresh id, a 10-byte PLY upload, now.

#include "api/job.h"

namespace countershade::testing {

api::Job sample_job();

}  // namespace countershade::testing
