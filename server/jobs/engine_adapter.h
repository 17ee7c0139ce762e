#pragma once
// The real engine behind JobEngine: engine/pipeline/enhance.h, params.h and mesh_reader.h.

#include <memory>

#include "server/jobs/job_engine.h"

namespace countershade::server {

std::unique_ptr<JobEngine> make_engine_adapter();

}  // namespace countershade::server
