#pragma once
// One line per event on stderr: "2026-12-13T10:00:00.123Z level message". Thread-safe.
// Callers never pass tokens or request headers. A message never spans lines: line breaks and
// other control characters in it are escaped, so a file name or an error text cannot forge a
// line of its own.
//
// A job's life is logged as event lines, one per event, that a script can split on spaces:
//   ... info job=ID event=accepted file=bunny.obj format=obj bytes=3088427 vertices=35947
//   ... info job=ID event=started attempt=1 queued_s=0.0
//   ... info job=ID event=stage stage=ambient_occlusion
//   ... info job=ID event=succeeded seconds=21.4 vertices=35947
//   ... warning job=ID event=failed code=bad_mesh message="no faces in the file"
//   ... info job=ID event=canceled while=running
//   ... info job=ID event=spooled printer=lab entry=3 auto=yes
//   ... info job=ID event=print_sending printer=lab entry=3 attempt=1
//   ... warning job=ID event=print_retry printer=lab entry=3 attempt=1 error="..."
//   ... info job=ID event=printed printer=lab entry=3 attempts=2
// so `journalctl -u countershade | grep job=ID` tells one job's whole story.

#include <initializer_list>
#include <string>
#include <string_view>

namespace countershade::printer {
struct SpoolEntry;
}

namespace countershade::server {

void log_line(std::string_view level, std::string_view message);
/// Tests silence the log.
void set_log_enabled(bool enabled);

/// key=value in an event line.
struct LogField {
  std::string_view key;
  std::string value;
};
/// "job=ID event=EVENT key=value ..." as one log line.
void log_job_event(std::string_view level, std::string_view job_id, std::string_view event,
                   std::initializer_list<LogField> fields = {});
/// A spool entry's state change as an event line of its job (print_sending, print_retry,
/// printed, print_failed, print_canceled); a new pending entry is logged where it is spooled.
void log_spool_change(const printer::SpoolEntry& entry);

/// A value as it appears after "key=": unchanged when it is a plain word, else in double
/// quotes with \" \\ \n \r \t and \xNN escapes.
std::string log_value(std::string_view text);
/// Seconds with one decimal, "21.4".
std::string log_seconds(double seconds);

}  // namespace countershade::server
