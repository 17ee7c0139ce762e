#pragma once
// The job-parameter flags that `enhance` and `preview` share: --params FILE.json, then the
// flags overriding the file key by key (--height-mm | --scale | --fit, --orient, --rays,
// --lighting, --light-dir, --spread-deg, --sss, --radius-mm, --iterations, --thin-light,
// --strength, --amplitude, --base-color, --layer-mm, --seed). The result is Params JSON,
// validated by the engine.

#include <nlohmann/json.hpp>

#include "cli/arguments.h"

namespace countershade::cli {

/// Takes the flags above out of a; throws UsageError, IoError (unreadable file) or
/// ParamError (not JSON, not an object).
nlohmann::json params_json_from(Arguments& a);
/// Only the sizing flags (--height-mm | --scale | --fit, --orient) and --layer-mm, over the
/// keys of j: `info` sizes a scan with them exactly as `enhance` would print it. Throws
/// UsageError.
void sizing_json_from(Arguments& a, nlohmann::json& j);

}  // namespace countershade::cli
