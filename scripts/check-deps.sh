#!/usr/bin/env bash
# The dependency rule of every crate's module doc, enforced: each crate's normal dependency tree
# (`cargo tree -e normal`) must not contain what its doc says it never depends on, and where the doc
# lists the only crates it may use, its direct dependencies are exactly within that list.
# Called by scripts/test.sh; exits 1 naming the crate, the dependency and the rule.
set -euo pipefail
cd "$(dirname "$0")/.."

stack=(config-rules trajectory-planner plant-sim command-gate controller monitor bus device-link hardware-bridge)
failed=0

tree() { cargo tree -p "$1" -e normal --prefix none --offline 2>/dev/null || cargo tree -p "$1" -e normal --prefix none; }
direct() { cargo tree -p "$1" -e normal --depth 1 --prefix none --offline 2>/dev/null | tail -n +2 || true; }

# never CRATE WHY DEP...: none of DEP anywhere in CRATE's tree.
never() {
    local crate=$1 why=$2
    shift 2
    local deps
    deps=$(tree "$crate" | awk '{print $1}' | sort -u)
    for dep in "$@"; do
        [[ -z "$dep" || "$dep" == "$crate" ]] && continue
        if grep -qx "$dep" <<<"$deps"; then
            echo "error: $crate depends on $dep: $why ($crate/src/lib.rs)" >&2
            failed=1
        fi
    done
}

# only CRATE WHY ALLOWED...: every direct dependency of CRATE is one of ALLOWED.
only() {
    local crate=$1 why=$2
    shift 2
    local dep
    for dep in $(direct "$crate" | awk '{print $1}' | sort -u); do
        if ! printf '%s\n' "$@" | grep -qx "$dep"; then
            echo "error: $crate depends on $dep: $why ($crate/src/lib.rs)" >&2
            failed=1
        fi
    done
}

ipc=(bus iceoryx2 core_affinity signal-hook tracing libc rustix)
only config-rules "it must never depend on any crate but std and thiserror" thiserror
only trajectory-planner "no other crate of the stack but config-rules, no I/O" config-rules nalgebra serde thiserror
never trajectory-planner "a pure core: no IPC" "${ipc[@]}" "${stack[@]/config-rules/}"
never plant-sim "it sees only voltages in and measurements out: no controller, planner, hardware or IPC" \
    controller trajectory-planner hardware-bridge device-link monitor "${ipc[@]}"
never controller "it sees only references and joint states: no hardware, IPC or other core" \
    plant-sim trajectory-planner hardware-bridge device-link monitor "${ipc[@]}"
only command-gate "a pure core: its only dependency is nalgebra (no IPC, clocks, threads or other core)" nalgebra
only monitor "its only non-std dependencies are config-rules, serde, sci-rs and hdrhistogram" \
    config-rules serde sci-rs hdrhistogram
never monitor "a pure core: no IPC" "${ipc[@]}"
never bus "it moves the cores' data, it does not compute it" \
    controller plant-sim trajectory-planner monitor hardware-bridge device-link
only device-link "no std, no allocator, no other crate of the stack: crc and zerocopy only" crc zerocopy
never hardware-bridge "deterministic steps over plain data: no bus, iceoryx2, clocks or threads" \
    "${ipc[@]}" controller plant-sim trajectory-planner monitor

never system-config "it reads files and validates data: no runtime, recording, report or UI" \
    runtime recording report offline ratatui plotters mcap
only offline "only the cores, the configuration, nalgebra and thiserror: no bus, clock, threads or files" \
    system-config config-rules trajectory-planner plant-sim controller monitor identification nalgebra thiserror
only recording "the bus's message types, never its ports: data in, files out" \
    system-config trajectory-planner controller monitor bus serde serde_json toml thiserror mcap nalgebra csv schemars
only identification "a pure core: the cores' types, nalgebra, serde, sci-rs and thiserror; no IPC, clock, threads or files" \
    config-rules controller nalgebra serde sci-rs thiserror
only tuning "the offline composition scored in parallel: the configuration, the cores, rayon and its random numbers; no bus, runtime or UI" \
    system-config config-rules controller offline monitor nalgebra rayon rand rand_chacha rand_distr toml thiserror
never tuning "the offline composition scored in parallel: no runtime, launcher, recording, report or UI" \
    runtime launcher recording report ratatui indicatif
never recording "data in, files out: no runtime, report or UI" runtime report ratatui plotters
only report "files in, pictures and text out: no bus, runtime, clock or threads" \
    recording offline system-config monitor serde serde_json thiserror plotters epaint_default_fonts
never runtime "the binary parses, the runtime runs: no command-line parser, no launcher" scara clap launcher
never launcher "the binary parses, the launcher runs the set: no command-line parser" scara clap
never bench "the binary parses, the benches measure: no command-line parser" scara clap
# The scara package is a thin command: its library only re-exports the crates above.
if grep -vE '^(//!.*|pub use [a-z_:{}, ]+;|)$' src/lib.rs | grep -q .; then
    echo "error: src/lib.rs holds more than re-exports: the scara package must stay a thin command over the crates" >&2
    failed=1
fi

if [[ $failed -ne 0 ]]; then
    exit 1
fi
echo "dependency rules: every crate keeps its module doc's rule"
