#!/usr/bin/env bash
# Prepares a machine with a Rust toolchain for horizon's build and tests.
# Idempotent; CI runs it first.
#
# No system packages: every dependency is Rust. iceoryx2 0.10 binds the OS
# through libc on Linux (bindgen is not in the build graph:
# `cargo tree -e build -i bindgen` prints nothing, nor does `-i cc`), so
# neither libclang nor a C compiler is needed beyond the linker the Rust
# toolchain itself uses.
set -euo pipefail

command -v cargo >/dev/null || { echo "install-deps: cargo not found; install a Rust toolchain (rustup) first" >&2; exit 1; }
command -v cc >/dev/null || echo "install-deps: warning: no \`cc\` on PATH; rustc links through it on Linux (Debian: apt-get install gcc)" >&2
cargo fetch --locked 2>/dev/null || cargo fetch
