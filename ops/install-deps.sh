#!/usr/bin/env bash
# Installs what horizon needs on a fresh Debian machine with a Rust toolchain.
# Idempotent; run as root (CI does) or with sudo.
set -euo pipefail

need_apt=()
# iceoryx2's platform layer generates bindings with bindgen, which needs libclang.
if ! ldconfig -p 2>/dev/null | grep -q 'libclang'; then
  need_apt+=(libclang-dev clang)
fi
if [ ${#need_apt[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need_apt[@]}"
fi

command -v cargo >/dev/null || { echo "install-deps: cargo not found; install a Rust toolchain (rustup) first" >&2; exit 1; }
cargo fetch --locked 2>/dev/null || cargo fetch
