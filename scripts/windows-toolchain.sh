#!/usr/bin/env bash
# Installs, from Debian's packages when missing, what the Windows x64 build and its test need:
# Debian's rustc/cargo 1.63 with the standard library for x86_64-pc-windows-gnu (rustup cannot
# add targets on this kind of machine), the MinGW-w64 C compiler and linker, and wine64.
# Idempotent and quiet; errors go to stderr. Must run as root (or with sudo available).
set -euo pipefail
packages=(rustc cargo libstd-rust-dev-windows gcc-mingw-w64-x86-64 wine64)
missing=()
for p in "${packages[@]}"; do
    dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "windows-toolchain.sh: installing ${missing[*]} from Debian" >&2
if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
log="$(mktemp)"
if ! { $SUDO apt-get -o DPkg::Lock::Timeout=600 update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${missing[@]}"; } >"$log" 2>&1; then
    echo "windows-toolchain.sh: apt-get install failed:" >&2
    tail -n 30 "$log" >&2
    rm -f "$log"
    exit 1
fi
rm -f "$log"
