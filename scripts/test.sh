#!/usr/bin/env bash
# The project's test command: set up the machine, then formatting, lints and every test.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --release -- -D warnings
cargo test --workspace --release
# Every crate keeps the dependency rule of its module doc (the pure cores free of IPC, the bus
# free of the cores, device-link and config-rules on their own).
./scripts/check-deps.sh
