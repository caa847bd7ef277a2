#!/usr/bin/env bash
# Set up everything the tests need on a fresh Debian machine, then run them.
# Usage: bash scripts/test.sh [pytest arguments]
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v chromium >/dev/null 2>&1; then
    if [ "$(id -u)" = "0" ]; then
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
    else
        sudo apt-get update -qq
        sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
    fi
fi

python -m pip install -q --disable-pip-version-check ".[test]"

# The package's own lint and type checks fail the build when they fail.
python -m ruff check tossopt tests benchmarks scripts
python -m mypy tossopt

# Run from outside the checkout, so the tests use the installed package (robots/ included).
export MPLBACKEND=Agg
status=0
python -m pytest -p no:cacheprovider "$@" || status=$?
if [ "$status" = "5" ]; then
    echo "pytest collected no tests: that is a failure here" >&2
    exit 1
fi
exit "$status"
