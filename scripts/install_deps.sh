#!/usr/bin/env bash
# Installs every build and test dependency of evtraj from Debian 12 packages (run as root).
# The one list of packages: README and .ci/run both call this script.
set -euo pipefail
packages=(
  cmake g++ make pkg-config git
  clang-format             # .ci/run: the formatting check
  libbullet-dev            # sim: rigid-body physics
  libeigen3-dev            # core: linear algebra, LSTM
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libopencv-videoio-dev  # images, plots, video
  libosmesa6-dev           # emulator: off-screen OpenGL renderer
  nlohmann-json3-dev       # scenes, manifests, results
  libcli11-dev             # command line
  libgtest-dev libgmock-dev googletest  # tests
  libbenchmark-dev         # micro-benchmarks
  libceres-dev             # sim: real-to-sim calibration (nonlinear least squares)
  slurmctld slurmd slurm-client munge  # tests/slurm: the single-node Slurm cluster of the slurm test
  python3-numpy            # tests: .npy/.npz files open in numpy; the Python example predictor
)
if [ "$(id -u)" -ne 0 ]; then
  echo "install_deps.sh: must run as root (apt-get); try: sudo $0" >&2
  exit 1
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps.sh: all ${#packages[@]} packages already installed"
  exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
