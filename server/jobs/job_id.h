#pragma once
// Job ids: 128 random bits from the kernel's CSPRNG (getrandom), as 32 lower-case hex digits,
// so ids can be neither guessed nor enumerated.

#include <string>
#include <string_view>

namespace countershade::server {

std::string new_job_id();
/// 32 lower-case hex digits (also keeps ids safe to use in file names).
bool is_valid_job_id(std::string_view id);

}  // namespace countershade::server
