#!/bin/sh
# Builds the wmr program, installs the harness's dependencies and runs its tests.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
cd "$here/.."
cargo build --release --quiet --bin wmr
venv=$(sh "$here/install.sh")
"$venv/bin/python" -m unittest discover -s "$here" -p 'test_*.py' -v
