#!/usr/bin/env bash
# Set up evohum on Debian 12: system packages, a virtual environment in .venv with the
# package and its extras, and the C++ test build in build/ctest. Safe to re-run.
# Usage: bash scripts/setup.sh    (afterwards: source .venv/bin/activate)
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PACKAGES=(
  build-essential pkg-config cmake ninja-build
  python3 python3-venv python3-dev
  libode-dev libeigen3-dev liburdfdom-dev liburdfdom-tools
  libgtest-dev nlohmann-json3-dev
  chromium chromium-driver
)

missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then
    if ! command -v sudo > /dev/null; then
      echo "evohum setup: these Debian packages are missing and there is no sudo to install them:" >&2
      echo "  ${missing[*]}" >&2
      echo "install them as root (su -c 'apt-get install ${missing[*]}'), then run this again" >&2
      exit 1
    fi
    SUDO="sudo"
  fi
  echo "evohum setup: installing Debian packages: ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  echo "evohum setup: creating the virtual environment .venv"
  "$PYTHON" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
# Ray (evohum[ray], not in [all]) is installed under CI=true, so its tests run there;
# elsewhere they are skipped unless it is installed (EVOHUM_EXTRAS=all,ray does that).
EXTRAS=${EVOHUM_EXTRAS:-all}
# CI also builds the documentation site (evohum[docs]: mkdocs, mkdocs-material, mkdocstrings).
if [ "${CI:-}" = "true" ]; then EXTRAS="$EXTRAS,ray,docs"; fi
# The C++ tests build beside the package install (pip spends most of its time fetching
# wheels, the test build compiling), so the two overlap.
echo "evohum setup: building the C++ tests in build/ctest (in the background)"
( cmake -S . -B build/ctest -G Ninja -DCMAKE_BUILD_TYPE=Release -DEVOHUM_BUILD_PYTHON=OFF \
  && cmake --build build/ctest ) > build-ctest.log 2>&1 &
ctest_build=$!
echo "evohum setup: building and installing evohum[$EXTRAS] into .venv"
.venv/bin/python -m pip install -q ".[$EXTRAS]"
if ! wait "$ctest_build"; then
  tail -50 build-ctest.log
  echo "evohum setup: the C++ test build failed (above)" >&2
  exit 1
fi
rm -f build-ctest.log
echo "evohum setup: done"
