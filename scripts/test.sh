#!/usr/bin/env bash
# The project's test command: set up the machine, then formatting, lints and every test.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --release -- -D warnings
cargo test --workspace --release
# The pure cores must never depend on the bus or on iceoryx2.
for core in trajectory-planner controller plant-sim monitor; do
    if cargo tree -p "$core" -e normal --prefix none | grep -E -q "^(bus|iceoryx2) "; then
        echo "error: $core depends on the bus: the cores must stay free of IPC" >&2
        exit 1
    fi
done
