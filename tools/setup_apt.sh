#!/usr/bin/env bash
# Installs the Debian packages owmr needs (Debian 12). Run by `make setup`.
# As root it runs apt-get; otherwise it prints the exact command and fails.
# A second run only asks dpkg and takes well under a second.
set -euo pipefail

# Always needed: the Cortex-M4 cross toolchain and its C library, the
# emulator for the target test suite, can-utils for bus tools and tests,
# valgrind for the host instruction counts.
pkgs=(gcc make gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm can-utils valgrind)
# The planner reads ROS map_server maps: YAML (libyaml) and PNG (libpng).
pkgs+=(libpng-dev libyaml-dev)
# `make lint` (inside `make test`): the formatting check and the static analyser.
pkgs+=(clang-format cppcheck)
# `make fuzz` (its short run is a suite of `make test`): libFuzzer, ASan and UBSan
# come with clang and its runtime libraries.
pkgs+=(clang libclang-rt-dev)

# The venv needs ensurepip, which Debian ships separately.
if ! python3 -c 'import ensurepip, venv' 2>/dev/null; then
  pkgs+=(python3-venv)
fi

# Without SocketCAN in the running kernel, `owmr vcan` boots a QEMU guest
# running Debian's kernel, which needs these (see docs/vcan.md).
kernel_has_socketcan() {
  python3 - <<'PY' 2>/dev/null
import socket, sys
try:
    socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
except OSError:
    sys.exit(1)
PY
}
need_guest=0
if ! kernel_has_socketcan && ! { command -v modprobe >/dev/null && modprobe -n -q vcan 2>/dev/null; }; then
  need_guest=1
  pkgs+=(qemu-system-x86 busybox-static kmod)
fi

# The guest's kernel is resolved through apt's package lists: make sure they exist.
ensure_kernel_lists() {
  [ "$need_guest" = 1 ] || return 0
  apt-cache depends linux-image-amd64 2>/dev/null | grep -q 'linux-image-[0-9]' && return 0
  if [ "$(id -u)" -eq 0 ]; then
    echo "setup: apt-get update (for the guest kernel's package lists)"
    apt-get update -qq
  else
    echo "warning: apt has no package lists; run as root: apt-get update" >&2
  fi
}

missing=()
for p in "${pkgs[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [ "$status" = "install ok installed" ] || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  ensure_kernel_lists
  exit 0
fi

cmd="apt-get update && apt-get install -y --no-install-recommends ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  echo "error: owmr needs these Debian packages: ${missing[*]}" >&2
  echo "run as root:  $cmd" >&2
  echo "then run 'make setup' again." >&2
  exit 1
fi
echo "setup: apt-get install ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
ensure_kernel_lists
