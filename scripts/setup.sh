#!/usr/bin/env bash
# Installs what a fresh machine lacks to build and test the project. Idempotent: a second run
# installs nothing. Called by scripts/test.sh and scripts/run.sh; safe to run by hand.
set -euo pipefail
cd "$(dirname "$0")/.."

say() { printf 'setup: %s\n' "$*" >&2; }

# Rust: the toolchain comes with the machine (rustup); make sure the lint tools are there.
if ! command -v cargo >/dev/null 2>&1; then
    say "cargo not found: install Rust with rustup (https://rustup.rs) first"
    exit 1
fi
for component in rustfmt clippy; do
    if ! rustup component list --installed 2>/dev/null | grep -q "^${component}"; then
        say "installing rust component ${component}"
        rustup component add "${component}"
    fi
done

# Debian packages the build needs (none yet for the offline tools: the plot font is compiled in).
apt_packages=()
missing=()
for pkg in "${apt_packages[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
    say "installing Debian packages: ${missing[*]}"
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi

# Python: the iceoryx2 bindings for the example client (examples/python/), in the project's venv.
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c "import iceoryx2" 2>/dev/null; then
    say "creating .venv with the iceoryx2 Python bindings"
    python3 -m venv .venv
    .venv/bin/pip install --quiet "iceoryx2==0.10.0"
fi
