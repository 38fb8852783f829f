#!/bin/sh
# Creates a fresh virtual environment (python/.venv, or the folder given), installs the
# package from this repository with `pip install ./python` (pip fetches maturin for the build;
# the wheel is built in the workspace's target/, so it reuses what `cargo test --release` has
# built) and the pinned test requirements, then runs the tests against the wmr program
# ($WMR, else built here).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
cd "$here/.."
if [ -z "${WMR:-}" ]; then
    cargo build --release --quiet --bin wmr
    WMR="$PWD/target/release/wmr"
fi
export WMR
venv=${1:-$here/.venv}
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check -r "$here/requirements.txt" ./python
# From the tests' folder, so that `import wmr` is the installed package, not python/wmr/.
cd "$here/tests"
"$venv/bin/python" -m pytest -q -p no:cacheprovider
