#!/usr/bin/env bash
# Common set-up for demo.sh and test.sh: install the Debian packages glint needs
# (only those missing, one `apt-get update` first), then fetch the assets.
# Sourced, not run: it defines GLINT_ROOT and leaves the shell in the repository root.
set -euo pipefail
GLINT_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$GLINT_ROOT"

GLINT_PACKAGES=(
  build-essential cmake pkg-config git ca-certificates
  libembree-dev libeigen3-dev libassimp-dev libosmesa6-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libpcg-cpp-dev
  libtbb-dev libpng-dev libssl-dev libnlopt-dev
  libopenmpi-dev openmpi-bin libcairo2-dev fonts-dejavu-core chromium poppler-utils
  python3 python3-dev pybind11-dev python3-pybind11 python3-numpy python3-pytest python3-matplotlib
)

glint_missing_packages() {
  local p
  for p in "$@"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
      echo "$p"
    fi
  done
}

glint_install_packages() {
  local missing
  missing=$(glint_missing_packages "$@")
  [ -z "$missing" ] && return 0
  echo "glint setup: installing missing packages:" $missing
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "glint setup: need root or sudo to install:" $missing >&2; exit 1; }
    sudo="sudo"
  fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -q
  # shellcheck disable=SC2086
  $sudo apt-get install -y -q --no-install-recommends $missing
}

# npm fetches the hand asset; NodeSource-style installs ship it inside `nodejs`,
# Debian ships it as its own package: only ask apt for it when there is none.
command -v npm >/dev/null || GLINT_PACKAGES+=(npm)
glint_install_packages "${GLINT_PACKAGES[@]}"

# Extra packages for one script (scripts/fuzz.sh: clang and its libFuzzer runtime).
glint_ensure_packages() { glint_install_packages "$@"; }
if ! command -v npm >/dev/null; then
  echo "glint setup: npm is missing after install" >&2; exit 1
fi
"$GLINT_ROOT/scripts/fetch-assets.sh"
