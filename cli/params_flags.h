#pragma once
// The job-parameter flags that `enhance` and `preview` share: --params FILE.json, then the
// flags overriding the file key by key (--height-mm | --scale | --fit, --orient, --rays,
// --lighting, --light-dir, --spread-deg, --sss, --radius-mm, --iterations, --thin-light,
// --strength, --amplitude, --base-color, --layer-mm, --printer-model, --seed). The result is
// Params JSON, validated by the engine. --printer-model takes a built-in profile's name
// (engine/printers/builtin_profiles.h) or a FILE.json holding a profile of one's own.

#include <nlohmann/json.hpp>

#include "cli/arguments.h"
#include "engine/printers/printer_profile.h"

namespace countershade::cli {

/// Takes the flags above out of a; throws UsageError, IoError (unreadable file) or
/// ParamError (not JSON, not an object).
nlohmann::json params_json_from(Arguments& a);
/// Only the sizing flags (--height-mm | --scale | --fit, --orient), --layer-mm and
/// --printer-model, over the
/// keys of j: `info` sizes a scan with them exactly as `enhance` would print it. Throws
/// UsageError.
void sizing_json_from(Arguments& a, nlohmann::json& j);
/// --printer-model alone, as a profile (the default without it), for commands that take no
/// job params (pack). Throws IoError or ParamError("--printer-model").
PrinterProfile printer_model_from(Arguments& a);

}  // namespace countershade::cli
