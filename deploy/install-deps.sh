#!/usr/bin/env bash
# Installs every build, test and run dependency of countershade from Debian 12 packages.
# Idempotent: when everything is already installed it checks quietly and exits.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libopenmesh-dev libembree-dev libdraco-dev nlohmann-json3-dev
  libtbb-dev libeigen3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libboost-dev libboost-system-dev libsqlite3-dev libssl-dev wrk
  libpq-dev postgresql-15  # the PostgreSQL store (libpq); initdb and pg_ctl for its tests' cluster
  libusb-1.0-0-dev umockdev libumockdev-dev libpng-dev
  libjpeg62-turbo-dev libassimp-dev  # textured scans: JPEG images; OBJ+MTL, glTF/GLB, PLY with UVs
  assimp-testmodels  # real textured models for the tests (/usr/share/assimp/models)
  lib3mf-dev  # 3MF output with colour (Materials and Properties extension)
  libzip-dev  # the service's ZIP uploads of textured scans (checked, then unpacked) and result.zip
  clang-format clang-tidy
  sqlite3 systemd  # deploy/backup.sh, restore.sh; systemd-analyze for tests/deploy
  python3
  clang libclang-rt-14-dev
)
# The browser tests (tests/web): Debian's chromium, and node with npm for playwright-core; npm
# also installs @redocly/cli, the OpenAPI linter of tests/api. A node that already brings its
# own npm (e.g. NodeSource's) must not get Debian's npm beside it.
packages+=(chromium nodejs)
if ! command -v npm >/dev/null; then packages+=(npm); fi
# --fidelity: the print simulator of tests/fidelity (a benchmark, not run by CI): Blender's
# Cycles path tracer, and numpy and SciPy for Debian's own python3.
if [ "${1:-}" = "--fidelity" ]; then packages+=(blender python3-numpy python3-scipy); fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
