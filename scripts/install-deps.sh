#!/usr/bin/env bash
# Installs the Debian packages RSV needs to build, test and run its demo.
# Idempotent: packages already present are not touched; runs apt-get only when
# something is missing. Needs root (or sudo) on Debian/Ubuntu; never prompts.
set -euo pipefail

packages=(
  build-essential cmake pkg-config      # compiler, CMake >= 3.25, CTest
  clang libclang-rt-14-dev libomp-14-dev  # ThreadSanitizer and libFuzzer builds (make test-tsan, make fuzz)
  clang-format-14                         # scripts/check-format.sh (CI: the sources against .clang-format)
  libhdf5-dev hdf5-tools                # HDF5 input/output (+ h5dump for debugging)
  libcjson-dev                          # JSON output (rsv info --json) and the server API
  libmicrohttpd-dev                     # rsv serve: the viewer's HTTP server
  chromium                              # the viewer's end-to-end test (headless, Playwright)
  libpng-dev                            # PNG output
  libcairo2-dev fonts-dejavu-core       # figure annotation (axes, colour bars, labels)
  ffmpeg                                # rsv movie (H.264 MP4)
  python3 python3-numpy python3-h5py python3-scipy  # independent references in tests
  python3-dev python3-setuptools python3-pytest   # the Python package (python/) and its tests
  python3-xrayutilities python3-matplotlib python3-tqdm  # its example (examples/) and progress bar
  python3-vtk9                          # rsv grid's .vti read back by VTK, and the VTK benchmark
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$'; then
    missing+=("$p")
  fi
done
# Node.js runs the end-to-end test's Playwright; a machine may already have it from
# elsewhere (NodeSource), so Debian's packages are only asked for when it is missing.
command -v node >/dev/null 2>&1 || missing+=(nodejs)
command -v npm >/dev/null 2>&1 || missing+=(npm)
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  SUDO="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q || { echo "install-deps: apt-get update failed" >&2; exit 1; }
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}" \
  || { echo "install-deps: apt-get install failed for: ${missing[*]}" >&2; exit 1; }
