#include "support/sample_job.h"

#include <string>

#include "server/jobs/job_id.h"
#include "server/jobs/job_store.h"

namespace countershade::testing {

api::Job sample_job() {
  api::Job job;
  job.id = server::new_job_id();
  job.filename = "a.ply";
  job.format = "ply";
  job.size_bytes = 10;
  job.sha256 = std::string(64, '0');
  job.created_at_ms = server::now_ms();
  return job;
}

}  // namespace countershade::testing
