#!/usr/bin/env bash
# The main job: the paper's comparison, fuzzy-SMC against the two-dead-zone SMC, offline.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cargo run --release --quiet -- compare configs/fsmc.toml configs/smc-two-dead-zones.toml "$@"
