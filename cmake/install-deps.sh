#!/usr/bin/env bash
# Installs every Debian 12 package facebooth needs to build, test and run.
# Idempotent and non-interactive; run as root (or through sudo) on a fresh Debian 12 machine.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git
  # hardware layer
  libgpiod-dev gpiod libcamera-dev
  # geometry, vision, rendering
  libeigen3-dev libopencv-dev libembree-dev libvtk9-dev libnanoflann-dev
  libcairo2-dev  # the consultation report PDF and PNG pages (facebooth report)
  libsuitesparse-dev  # CHOLMOD: the deformer's band factorization (appliance/deform)
  # file formats and command line
  libtinygltf-dev nlohmann-json3-dev libstb-dev libcli11-dev libspdlog-dev
  # UI and landmarks (used by the client and the landmark adapter)
  libglfw3-dev libosmesa6-dev libimgui-dev libdlib-dev libdlib-data
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  libopencv-contrib-dev  # decode_bench only: OpenCV GrayCodePattern as the reference
  libcgal-dev  # deform_bench only: CGAL Surface_mesh_deformation (ARAP), the reference the deformer is timed against
  poppler-utils  # cli_report_pdf only: pdfinfo, pdftoppm and pdftotext read the report PDF back (an independent reader)
)

if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then exec sudo -E bash "$0" "$@"; fi
  echo "install-deps.sh: needs root (apt-get); run it as root or install sudo" >&2
  exit 1
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps.sh: all ${#packages[@]} packages already installed"
  exit 0
fi
echo "install-deps.sh: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps.sh: done"
