# Sourced by deploy/backup.sh and deploy/restore.sh: the checks both make of their two
# folders and of a copy of the job store. `name` is the calling script's name for messages.

die() {
  echo "$name: $*" >&2
  exit 1
}

# FROM must hold a job store and TO must not exist yet: neither script ever overwrites. Both
# work in TO.partial and rename it to TO when complete.
check_from_and_to() {
  command -v sqlite3 >/dev/null || die "needs sqlite3 (apt-get install sqlite3)"
  [ -f "$1/countershade.db" ] || die "no $1/countershade.db"
  [ ! -e "$2" ] || die "$2 exists already; move it aside first"
  [ ! -e "$2.partial" ] || die "an interrupted earlier run left $2.partial; look, then remove it"
}

check_integrity() {
  local check
  check=$(sqlite3 "$1" "PRAGMA integrity_check")
  [ "$check" = "ok" ] || die "$1 fails its integrity check: $check"
}

# "queued 1,succeeded 3"
job_summary() {
  local counts
  counts=$(sqlite3 "$1" "SELECT state || ' ' || count(*) FROM jobs GROUP BY state" | tr '\n' ',')
  echo "${counts%,}"
}
