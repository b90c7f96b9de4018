#!/usr/bin/env bash
# The project's test command: set up the machine, then formatting, lints and every test.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --release -- -D warnings
# device-link is no_std and allocation-free, proved by a build: a no_std static library with its
# own panic handler and no allocator links it (device-link/no-std-check); std anywhere in its
# dependency graph is a duplicate `panic_impl`, alloc a missing global allocator.
if ! cargo rustc --release -p device-link-no-std-check --crate-type staticlib -- -C panic=abort; then
    echo "error: device-link (or a crate it depends on) uses std or alloc: it must stay no_std and allocation-free" >&2
    exit 1
fi
cargo test --workspace --release
# Every crate keeps the dependency rule of its module doc (the pure cores free of IPC, the bus
# free of the cores, device-link and config-rules on their own).
./scripts/check-deps.sh
