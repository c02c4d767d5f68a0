#!/usr/bin/env bash
# Installs every Debian 12 package that safelane's build, tests and main job need, and only
# those that are missing. Idempotent; uses sudo when not root; waits for a held dpkg lock.
set -euo pipefail

packages=(
  g++ cmake make pkg-config git                      # toolchain
  coinor-libipopt-dev libeigen3-dev libsundials-dev libnlopt-cxx-dev   # numerical core
  nlohmann-json3-dev libcli11-dev                    # JSON, command line
  libssl-dev                                         # SHA-256 of model files (libcrypto)
  catch2 libbenchmark-dev                            # tests, benchmarks
  python3-matplotlib                                 # figures (/usr/bin/python3)
  python3-scipy python3-statsmodels python3-pytest   # safelane report's statistics and their tests
  pybind11-dev python3-dev python3-numpy python3-pandas  # the Python package's compiled module (python/, SAFELANE_PYTHON)
  libopenmpi-dev openmpi-bin                         # MPI mode of benchmark closed-loop (optional at build time)
  clang-14 libclang-rt-14-dev                        # libFuzzer harnesses (tests/fuzz, CI's fuzz step)
  slurm-wlm munge                                    # the Slurm job-array test (tests/cluster, scripts/slurm)
)
# slurm-wlm and munge start no daemon here: their postinst calls invoke-rc.d, which starts
# nothing without a known runlevel (no init system, as on CI) or when policy-rc.d forbids it,
# and under systemd slurmd/slurmctld wait for /etc/slurm/slurm.conf (ConditionPathExists).
# The test starts its own cluster (tests/cluster/local_cluster.sh).

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then sudo=(); else sudo=(sudo); fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get -o DPkg::Lock::Timeout=600 update -qq
"${sudo[@]}" apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${missing[@]}"
