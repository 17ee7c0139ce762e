#!/usr/bin/env bash
# Checks deploy/countershade.service and its companions with systemd's own tools:
#   1. `cmake --install` puts the binary where ExecStart= says (and the web page beside it);
#   2. `systemd-analyze verify` accepts the unit with no error and no warning;
#   3. `systemd-analyze security --offline` rates its exposure at most 2.5 (of 10);
#   4. `systemd-sysusers` creates the user the unit runs as, from deploy/countershade.sysusers;
#   5. deliberately broken copies (a misspelt directive, a missing binary) ARE reported, so
#      this check can fail.
# Exit 0: all good; 1: a check failed; 77: skipped (ctest SKIP_RETURN_CODE), because the tools
# are absent or cannot run here.
#   verify_unit.sh SOURCE_DIR BUILD_DIR
set -uo pipefail
source_dir=$1
build_dir=$2
deploy="$source_dir/deploy"
unit="$deploy/countershade.service"

skip() {
  echo "SKIP: $*"
  exit 77
}
fail() {
  echo "FAIL: $*"
  exit 1
}

command -v systemd-analyze >/dev/null || skip "systemd-analyze is not installed (Debian package systemd)"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# verify UNIT_FILE: prints what systemd-analyze said; fails when it said anything at all.
# (An unknown directive is only a warning with exit status 0, so the output counts too.)
verify() {
  local output status
  output=$(cd "$(dirname "$1")" && systemd-analyze verify "./$(basename "$1")" 2>&1)
  status=$?
  [ -n "$output" ] && printf '%s\n' "$output"
  [ $status -eq 0 ] && [ -z "$output" ]
}

# Can the tool run here at all (it needs no running systemd, but some containers break it)?
cat >"$work/sanity.service" <<'EOF'
[Unit]
Description=sanity check of systemd-analyze
[Service]
ExecStart=/bin/true
EOF
sanity=$(verify "$work/sanity.service") || skip "systemd-analyze verify cannot run here: $sanity"

echo "== cmake --install layout"
root="$work/root"
cmake --install "$build_dir" --prefix "$root/usr/local" >"$work/install.log" 2>&1 ||
  fail "cmake --install failed: $(tail -5 "$work/install.log")"
exec_start=$(sed -n 's/^ExecStart=\([^ ]*\).*/\1/p' "$unit")
[ -n "$exec_start" ] || fail "no ExecStart= in $unit"
[ -x "$root$exec_start" ] || fail "ExecStart=$exec_start, but cmake --install put no binary there"
echo "ok: $exec_start installed"
for doc in $(sed -n 's|^Documentation=file://||p' "$unit"); do
  [ -f "$root$doc" ] || fail "Documentation=file://$doc, but cmake --install put no file there"
  echo "ok: $doc installed"
done
if [ -f "$source_dir/server/www/index.html" ]; then
  [ -f "$root/usr/local/share/countershade/www/index.html" ] ||
    fail "the web page is not installed under share/countershade/www"
  echo "ok: share/countershade/www/index.html installed"
fi

echo "== systemd-analyze verify"
# The unit as installed, with ExecStart= pointing at the binary cmake just installed.
sed "s|^ExecStart=$exec_start|ExecStart=$root$exec_start|" "$unit" >"$work/countershade.service"
verify "$work/countershade.service" || fail "systemd-analyze verify reported the problems above"
echo "ok: no errors, no warnings"
# The role template as installed, made from the same unit (CMakeLists.txt), as one instance.
template="$root/usr/local/share/countershade/deploy/countershade@.service"
[ -f "$template" ] || fail "countershade@.service is not installed"
sed "s|^ExecStart=$exec_start|ExecStart=$root$exec_start|" "$template" >"$work/countershade@worker.service"
grep -q "^ExecStart=.* --role %i$" "$work/countershade@worker.service" ||
  fail "countershade@.service does not pass its instance as --role"
verify "$work/countershade@worker.service" || fail "systemd-analyze verify: countershade@worker"
echo "ok: countershade@worker, no errors, no warnings"

echo "== systemd-analyze security --offline"
systemd-analyze security --offline=yes "$work/countershade.service" 2>&1 | tail -1
systemd-analyze security --offline=yes --threshold=25 "$work/countershade.service" >/dev/null 2>&1 ||
  fail "exposure above 2.5: some hardening was dropped"

echo "== systemd-sysusers"
if command -v systemd-sysusers >/dev/null; then
  mkdir -p "$work/users/etc"
  systemd-sysusers --root="$work/users" "$deploy/countershade.sysusers" >/dev/null 2>&1 ||
    fail "systemd-sysusers rejected deploy/countershade.sysusers"
  user=$(sed -n 's/^User=//p' "$unit")
  group=$(sed -n 's/^Group=//p' "$unit")
  grep -q "^$user:" "$work/users/etc/passwd" || fail "sysusers does not create User=$user"
  grep -q "^$group:" "$work/users/etc/group" || fail "sysusers does not create Group=$group"
  grep -q "GROUP=\"$group\"" "$deploy/60-countershade-printer.rules" ||
    fail "the udev rule does not give the printer to group $group"
  echo "ok: user $user and group $group"
else
  echo "systemd-sysusers not installed: not checked"
fi

echo "== broken copies must be reported"
sed 's/^ProtectSystem=/ProtectSytem=/' "$work/countershade.service" >"$work/broken-key.service"
verify "$work/broken-key.service" >/dev/null && fail "a misspelt directive was not reported"
sed "s|^ExecStart=[^ ]*|ExecStart=$work/no-such-binary|" "$work/countershade.service" \
  >"$work/broken-exec.service"
verify "$work/broken-exec.service" >/dev/null && fail "a missing ExecStart binary was not reported"
echo "ok: both reported"
echo "PASS"
