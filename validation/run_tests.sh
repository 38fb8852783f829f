#!/bin/sh
# Builds the wmr program (unless $WMR names one already built), installs the harness's
# dependencies and runs its tests.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
cd "$here/.."
if [ -z "${WMR:-}" ]; then
    cargo build --release --quiet --bin wmr
fi
venv=$(sh "$here/install.sh")
"$venv/bin/python" -m unittest discover -s "$here" -p 'test_*.py' -v
