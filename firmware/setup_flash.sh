#!/usr/bin/env bash
# Installs OpenOCD for `make flash` (Debian 12). Run by `make setup-flash`, never
# by `make setup`: only a machine with a probe on USB needs it. As root it runs
# apt-get; otherwise it prints the exact command and fails, as tools/setup_apt.sh does.
set -euo pipefail

pkgs=(openocd)

missing=()
for p in "${pkgs[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [ "$status" = "install ok installed" ] || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

cmd="apt-get update && apt-get install -y --no-install-recommends ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  echo "error: make flash needs these Debian packages: ${missing[*]}" >&2
  echo "run as root:  $cmd" >&2
  exit 1
fi
echo "setup: apt-get install ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
