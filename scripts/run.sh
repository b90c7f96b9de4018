#!/usr/bin/env bash
# The main job: the process set (planner, controller, simulated plant) in realtime, with the
# embedded default configuration (the paper's fuzzy-SMC). Extra arguments go to `scara launch`,
# e.g. `scripts/run.sh --cycles 10` or `scripts/run.sh configs/smc-two-dead-zones.toml`.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cargo build --release --quiet
exec ./target/release/scara launch "$@"
