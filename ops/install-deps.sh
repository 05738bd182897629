#!/usr/bin/env bash
# Makes a Debian machine with a Rust toolchain ready to build and test
# horizon: idempotent, and on such a machine it installs nothing.
# Run as root (CI does) or with sudo.
#
# What the build and the tests need beyond Rust:
# - a C compiler as `cc`: rustc links through it, and criterion's `alloca`
#   build script (a dev-dependency of horizon-bench) compiles one C file.
#   rustup does not install it; Debian's `gcc` package does.
# - rustfmt and clippy (CI runs `cargo fmt --check` and `cargo clippy`);
#   rustup's default profile has both.
# Nothing else: on Linux iceoryx2 0.10 binds the OS through the libc crate.
# Its `bindgen` build dependency is compiled (with clang-sys's `runtime`
# feature, which loads libclang only when called) but its build scripts call
# it only for QNX, so libclang is never needed.
# - python3 with its venv module (Debian: python3-venv, which brings
#   ensurepip): tests/tests/python.rs makes a virtual environment at
#   target/python-venv and pip-installs python/ (horizon_client) with its
#   pinned dependencies from PyPI (iceoryx2==0.10.0, numpy, pytest).
# No test uses casadi, cyclictest or iox2; the comparison scripts in bench/
# need python3 with casadi (see bench/baseline/README.md), the tests do not.
set -euo pipefail

need_apt=()
command -v cc >/dev/null || need_apt+=(gcc libc6-dev)
command -v python3 >/dev/null || need_apt+=(python3)
# `python3 -m venv` needs ensurepip, which Debian ships in python3-venv.
python3 -c 'import ensurepip, venv' >/dev/null 2>&1 || need_apt+=(python3-venv)
if [ ${#need_apt[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need_apt[@]}"
fi

command -v cargo >/dev/null || { echo "install-deps: cargo not found; install a Rust toolchain (rustup) first" >&2; exit 1; }
for component in rustfmt clippy; do
  if ! cargo "${component/rustfmt/fmt}" --version >/dev/null 2>&1; then
    command -v rustup >/dev/null || { echo "install-deps: cargo $component missing and no rustup to add it" >&2; exit 1; }
    rustup component add "$component"
  fi
done
cargo fetch --locked 2>/dev/null || cargo fetch
