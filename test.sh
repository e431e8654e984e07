#!/usr/bin/env bash
# Runs every check and test of Scarab, installing what they need when it is missing.
# This is the README's test command and what CI (.ci/run) runs.
set -euo pipefail
cd "$(dirname "$0")"

need_target() {
  if ! rustup target list --installed | grep -qx "$1"; then
    echo "== installing rust target $1"
    rustup target add "$1"
  fi
}
need_component() {
  if ! rustup component list --installed | grep -q "^$1"; then
    echo "== installing rustup component $1"
    rustup component add "$1"
  fi
}

need_target thumbv7em-none-eabihf
need_component rustfmt
need_component clippy

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings
echo "== scarab-core builds no_std for thumbv7em-none-eabihf"
cargo build -p scarab-core --target thumbv7em-none-eabihf --release
echo "== tests"
cargo test --workspace --release
echo "== all checks passed"
