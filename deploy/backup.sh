#!/usr/bin/env bash
# Backs up a countershade data dir while the server runs (or not):
#   deploy/backup.sh DATA_DIR BACKUP_DIR
# BACKUP_DIR must not exist yet; it gets countershade.db and jobs/.
#
# Why this order: the job store is SQLite in WAL mode, so copying countershade.db alone may miss
# commits still in countershade.db-wal, and copying the two files while the server writes can
# tear them. sqlite3's .backup takes a consistent snapshot through SQLite itself. The job
# folders are copied after it: a job the snapshot records as succeeded wrote its results before
# that commit, so they are in the copy; a job that finished after the snapshot is queued or
# running in it and simply runs again after a restore. uploads/ (bodies being received, never
# answered 201) and the -wal/-shm and lock files are not needed.
# Run it as root or as the service user (it must be able to open the database for writing,
# which SQLite needs for the WAL index even to read).
set -euo pipefail
name=backup
source "$(dirname "$0")/data_dir_checks.sh"
if [ $# -ne 2 ]; then
  echo "usage: $0 DATA_DIR BACKUP_DIR" >&2
  exit 2
fi
data=$1
backup=$2
check_from_and_to "$data" "$backup"

mkdir -p "$backup.partial"
# A busy writer gets up to 10 s before the snapshot gives up.
sqlite3 "$data/countershade.db" ".timeout 10000" ".backup '$backup.partial/countershade.db'"
check_integrity "$backup.partial/countershade.db"
if [ -d "$data/jobs" ]; then
  # Hidden temporaries are results being written; the job reruns if it needs them.
  cp -a "$data/jobs" "$backup.partial/jobs"
  find "$backup.partial/jobs" -name '.*' -type f -delete
fi
sync -f "$backup.partial/countershade.db" 2>/dev/null || sync
mv "$backup.partial" "$backup"
echo "backup: $backup (jobs: $(job_summary "$backup/countershade.db"))"
