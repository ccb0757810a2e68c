#!/usr/bin/env bash
# Installs every system dependency of fmpc from Debian's archive. Idempotent:
# packages already present are skipped, and apt-get is not called at all when
# everything is installed. Usage: scripts/install-deps.sh
set -euo pipefail

packages=(
  cmake ninja-build g++ make pkg-config   # build
  libeigen3-dev                           # linear algebra (fixed-size vehicle maths, dense QP)
  libyaml-cpp-dev                         # scenario and vehicle files
  nlohmann-json3-dev                      # JSON (summary.json, fmpc qp --json), header-only
  libcli11-dev                            # command line of the fmpc tool
  libgtest-dev libgmock-dev               # unit tests
  libbenchmark-dev                        # benchmarks (fmpc_bench)
  libalglib-dev                           # peer QP solver, benchmarks only
  clang-format clang-tidy                 # formatting and lint checks in CI
  python3 python3-numpy python3-matplotlib  # figures (Debian's /usr/bin/python3)
  chromium                                # headless screenshot test of report.html
  python3-pytest python3-pandas           # Python package tests; pandas DataFrames from fmpc.run
  pybind11-dev python3-pybind11 python3-dev  # the Python package (import fmpc)
  zlib1g-dev                              # deflate of --log-format npz
  python3-distributed                     # fmpc sweep --dask (Dask distributed cluster)
  libtinyxml2-dev                         # GPX path files
  coinor-libipopt-dev                     # IPOPT: the NMPC reference (fmpc::nmpc only)
  libceres-dev                            # ceres/jet.h: automatic differentiation in fmpc::nmpc (header only)
  clang-14 libclang-rt-14-dev             # libFuzzer targets of every reader (scripts/fuzz.sh)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [[ ${#missing[@]} -eq 0 ]]; then
  exit 0
fi
echo "install-deps: installing ${missing[*]}" >&2
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
