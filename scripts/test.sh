#!/usr/bin/env bash
# Set up everything the tests need on a fresh Debian machine, then run them.
# Usage: bash scripts/test.sh [pytest arguments]   (test paths relative to the checkout's root)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"

if ! command -v chromium >/dev/null 2>&1; then
    if [ "$(id -u)" = "0" ]; then
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
    else
        sudo apt-get update -qq
        sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
    fi
fi

# Not editable: the tests below run against the package as a user gets it.
python -m pip install -q --disable-pip-version-check ".[test]"

# The package's own lint and type checks fail the build when they fail.
python -m ruff check tossopt tests benchmarks scripts notebooks
python -m mypy tossopt

# Run from outside the checkout, so the tests import the installed package (robots/ data
# included), not ./tossopt. The tests find the repository's own files (README.md, notebooks/,
# scripts/) through paths relative to themselves.
args=()
given_paths=0
for arg in "$@"; do
    if [[ "$arg" != -* && -e "$root/${arg%%::*}" ]]; then
        args+=("$root/$arg")
        given_paths=1
    else
        args+=("$arg")
    fi
done
if [ "$given_paths" = "0" ]; then
    args+=("$root/tests")
fi
workdir="$(mktemp -d)"
trap 'rm -rf "$workdir"' EXIT
cd "$workdir"
package="$(python -c 'import os, tossopt; print(os.path.dirname(os.path.abspath(tossopt.__file__)))')"
case "$package/" in
    "$root"/*)
        echo "tossopt imports from the checkout ($package), not the installed package: is PYTHONPATH set?" >&2
        exit 1
        ;;
esac
echo "testing the installed package at $package"

export MPLBACKEND=Agg
status=0
python -m pytest -p no:cacheprovider --rootdir "$root" "${args[@]}" || status=$?
if [ "$status" = "5" ]; then
    echo "pytest collected no tests: that is a failure here" >&2
    exit 1
fi
exit "$status"
