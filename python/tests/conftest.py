"""Shared fixtures: the wmr program (env WMR, else target/release/wmr) and a runner for it."""

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def program():
    """The program the tests compare with: $WMR, else the release build of this repository."""
    path = os.environ.get("WMR") or str(REPO / "target" / "release" / "wmr")
    return path if os.path.exists(path) else None


@pytest.fixture(scope="session")
def wmr_program():
    path = program()
    if path is None:
        pytest.skip("no wmr program: set WMR or run `cargo build --release`")
    return path


def run_lines(path, args, lines):
    """`wmr <args>` on JSON lines: one parsed output object per input line."""
    text = "".join(json.dumps(obj) + "\n" for obj in lines)
    done = subprocess.run([path, *args], input=text, capture_output=True, text=True, check=True)
    out = [json.loads(line) for line in done.stdout.splitlines()]
    assert len(out) == len(lines)
    return out
