#!/usr/bin/env bash
# Installs libclang-dev from Debian when no development libclang is present: the `fmi` crate
# (fmu-tests/rust-importer) generates its FFI bindings with bindgen at build time.
set -euo pipefail

have_libclang() {
    dpkg -s libclang-dev >/dev/null 2>&1 && return 0
    # A development libclang from elsewhere (LIBCLANG_PATH, or an unversioned libclang.so as
    # -dev packages install it) is fine too.
    [ -n "${LIBCLANG_PATH:-}" ] && return 0
    ls /usr/lib/llvm-*/lib/libclang.so /usr/lib/x86_64-linux-gnu/libclang.so >/dev/null 2>&1
}

if ! have_libclang; then
    echo "ensure-libclang: installing libclang-dev (bindgen needs it for the fmi crate)" >&2
    if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
    $SUDO apt-get -o DPkg::Lock::Timeout=600 update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -qq libclang-dev >/dev/null
fi
