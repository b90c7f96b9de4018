#!/usr/bin/env bash
# The law x sensor x estimator table of the README ("Real sensors"): every law on the ideal sensor
# (the paper's setting) and on the real arm's sensor (configs/real-arm.toml: 0.5 ms actuator lag,
# a 2^20 or 2^17 counts/rev encoder) under each estimator, one `scara compare --rows` run. With
# `--walk`, the observer's disturbance-walk sweep instead (what sets its bandwidth).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin scara
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
root=$(pwd)

# layer NAME BASE COUNTS KIND EXTRA: a file over configs/BASE with that encoder and estimator.
layer() {
    cat >"$dir/$1.toml" <<TOML
extends = "$root/configs/$2"
[plant.sim.non_ideal]
encoder_counts_per_rev = $3
[controller.estimator]
kind = "$4"
encoder_counts_per_rev = $3
$5
TOML
    echo "$dir/$1.toml"
}

files=()
if [[ "${1:-}" == "--walk" ]]; then
    for counts in 1048576 131072; do
        for walk in 0.003 0.01 0.03 0.1; do
            for law in fsmc smc; do
                base=real-arm.toml
                [[ $law == smc ]] && base=real-arm-smc.toml
                files+=("$(layer "$law-$counts-walk-$walk" "$base" "$counts" observer \
                    "disturbance_walk_nm_per_sqrt_s = [$walk, $walk]")")
            done
        done
    done
else
    for law in fsmc smc-two-dead-zones pd; do
        files+=("$root/configs/$law.toml")
    done
    for counts in 1048576 131072; do
        for kind in none filtered-difference observer differentiator; do
            for law in fsmc smc-two-dead-zones pd; do
                files+=("$(layer "$law-$counts-$kind" real-arm.toml "$counts" "$kind" \
                    "[controller]
law = \"$law\"")")
            done
        done
    done
fi
./target/release/scara compare --rows "${files[@]}"
