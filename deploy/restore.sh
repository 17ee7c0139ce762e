#!/usr/bin/env bash
# Restores a backup made by deploy/backup.sh into a data dir that does not exist yet, and checks
# it. Stop the service first, and move the old data dir aside rather than deleting it:
#   systemctl stop countershade
#   mv /var/lib/countershade /var/lib/countershade.old
#   deploy/restore.sh BACKUP_DIR /var/lib/countershade
#   systemctl start countershade   # StateDirectory= chowns the dir to the service user again
# Jobs that were queued or running at backup time run again after the start.
set -euo pipefail
name=restore
source "$(dirname "$0")/data_dir_checks.sh"
if [ $# -ne 2 ]; then
  echo "usage: $0 BACKUP_DIR DATA_DIR" >&2
  exit 2
fi
backup=$1
data=$2
check_from_and_to "$backup" "$data"
check_integrity "$backup/countershade.db"
mkdir -p "$data.partial"
cp -a "$backup/countershade.db" "$data.partial/countershade.db"
if [ -d "$backup/jobs" ]; then cp -a "$backup/jobs" "$data.partial/jobs"; fi
# Every succeeded job must have its results in the copy.
missing=0
while read -r id; do
  for file in result.wrl result.ply report.json; do
    if [ ! -f "$data.partial/jobs/$id/$file" ]; then
      echo "restore: job $id succeeded but $file is missing" >&2
      missing=1
    fi
  done
done < <(sqlite3 "$data.partial/countershade.db" "SELECT id FROM jobs WHERE state = 'succeeded'")
[ $missing -eq 0 ] || die "incomplete backup; $data.partial kept for inspection"
mv "$data.partial" "$data"
if id countershade >/dev/null 2>&1 && [ "$(id -u)" -eq 0 ]; then
  chown -R countershade:countershade "$data"
fi
echo "restore: $data (jobs: $(job_summary "$data/countershade.db"))"
