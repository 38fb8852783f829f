"""The examples run and say what they found."""

import pathlib
import subprocess
import sys

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def run(script, *args):
    done = subprocess.run([sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True, check=True)
    return done.stdout


def test_paper_example(tmp_path):
    out = run("paper.py", "--out", str(tmp_path))
    assert "dynamics and accelerations of 100,000 states" in out
    assert "paper manoeuvre: 601 samples, coordinates joints" in out
    # With matplotlib the figure is written, without it the script says so.
    assert (tmp_path / "figure4_python.png").exists() or "matplotlib is not installed" in out


def test_odometry_example():
    out = run("odometry.py")
    assert "unit 3 flagged from 20.0 s to 24.9 s" in out
    assert "slip-robust fit" in out and "plain fit" in out


def test_bench_example():
    out = run("bench.py", "--states", "2000", "--repeat", "2")
    assert "python: dynamics of 2000 states" in out
    assert "one state per call" in out
