#!/usr/bin/env bash
# Installs the Debian 12 packages the build needs. Idempotent: installs only what is missing.
# Needs root (apt-get) only when something is missing.
set -euo pipefail

packages=(
  cmake g++ ninja-build pkg-config
  libeigen3-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev catch2 libspdlog-dev
  libfastrtps-dev libfastcdr-dev fastddsgen default-jre-headless fastdds-tools
  libzstd-dev libssl-dev openssl iproute2 procps python3 python3-matplotlib bc slurm-wlm munge git
  libcpp-httplib-dev chromium curl
  python3-dev pybind11-dev python3-numpy python3-pytest
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# Node.js and npm run Foxglove's MCAP readers in the tests: any Node >= 18 (Debian 12's, or a
# newer one already on the machine).
if ! command -v node > /dev/null || ! command -v npm > /dev/null; then
  missing+=(nodejs npm)
fi

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  echo "setup: need root to install packages (run as root or with sudo)" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -q
apt-get install -y -q --no-install-recommends "${missing[@]}"
