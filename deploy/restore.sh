#!/usr/bin/env bash
# Restores a backup made by deploy/backup.sh into a data dir that does not exist yet, and checks
# it. Stop the service first, and move the old data dir aside rather than deleting it:
#   systemctl stop countershade
#   mv /var/lib/countershade /var/lib/countershade.old
#   deploy/restore.sh BACKUP_DIR /var/lib/countershade
#   systemctl start countershade   # StateDirectory= chowns the dir to the service user again
# Jobs that were queued or running at backup time run again after the start.
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: $0 BACKUP_DIR DATA_DIR" >&2
  exit 2
fi
backup=$1
data=$2
[ -f "$backup/countershade.db" ] || { echo "restore: no $backup/countershade.db" >&2; exit 1; }
[ ! -e "$data" ] || { echo "restore: $data exists; move it aside first" >&2; exit 1; }
check=$(sqlite3 "$backup/countershade.db" "PRAGMA integrity_check")
[ "$check" = "ok" ] || { echo "restore: the backup fails its integrity check: $check" >&2; exit 1; }
mkdir -p "$data.partial"
cp -a "$backup/countershade.db" "$data.partial/countershade.db"
if [ -d "$backup/jobs" ]; then cp -a "$backup/jobs" "$data.partial/jobs"; fi
# Every succeeded job must have its results in the copy.
missing=0
while read -r id; do
  for name in result.wrl result.ply report.json; do
    if [ ! -f "$data.partial/jobs/$id/$name" ]; then
      echo "restore: job $id succeeded but $name is missing" >&2
      missing=1
    fi
  done
done < <(sqlite3 "$data.partial/countershade.db" "SELECT id FROM jobs WHERE state = 'succeeded'")
[ $missing -eq 0 ] || { echo "restore: incomplete backup; $data.partial kept for inspection" >&2; exit 1; }
mv "$data.partial" "$data"
if id countershade >/dev/null 2>&1 && [ "$(id -u)" -eq 0 ]; then
  chown -R countershade:countershade "$data"
fi
jobs=$(sqlite3 "$data/countershade.db" "SELECT state || ' ' || count(*) FROM jobs GROUP BY state" | tr '\n' ',')
echo "restore: $data (jobs: ${jobs%,})"
