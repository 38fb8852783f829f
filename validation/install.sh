#!/bin/sh
# Creates a virtual environment for the validation harness (default validation/.venv, or
# the folder given) and installs its dependencies (requirements.txt) from the registry.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
venv=${1:-$here/.venv}
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check -r "$here/requirements.txt"
echo "$venv"
