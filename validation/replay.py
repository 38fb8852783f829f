#!/usr/bin/env python3
"""Replays a wmr run in MuJoCo: open loop, and joint-level PD plus feed-forward.

    python validation/replay.py [VEHICLE] [--manoeuvre FILE] [--out DIR]

Exports the vehicle (`wmr export --format mjcf`), runs `wmr simulate` at 10 ms samples,
replays the run's 2n joint torques in MuJoCo and prints the largest path, heading and
steering errors and the wheels' slip speeds; writes `replay.svg` (errors over time) and
`replay.json` (the figures) to the output folder.
"""

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

import wmrmj
from plot import write_svg


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("vehicle", nargs="?", default="paper", help="bundled name or vehicle file")
    parser.add_argument("--manoeuvre", help="a manoeuvre file (default: the paper's)")
    parser.add_argument("--out", default="out/validation", help="output folder")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = validate(args.vehicle, args.manoeuvre)
    print(f"{args.vehicle}: MuJoCo {result['mujoco']}, 1 ms steps, wheel contact solref/solimp as exported")
    print(f"{'replay':<22} {'path (m)':>10} {'heading (rad)':>14} {'steering (rad)':>15} {'slip (m/s)':>11}")
    for name, e in result["errors"].items():
        print(f"{name:<22} {e['path']:>10.3e} {e['heading']:>14.3e} {e['steering']:>15.3e} {e['slip']:>11.3e}")
        if e["off_ground"]:
            print(f"  warning: a wheel left the ground at {e['off_ground']} samples")
    figures = {k: v for k, v in result.items() if k != "series"}
    (out / "replay.json").write_text(json.dumps(figures, indent=2) + "\n")
    write_svg(out / "replay.svg", result["series"], title=f"{args.vehicle} in MuJoCo")
    print(f"wrote {out / 'replay.json'} and {out / 'replay.svg'}")


def validate(vehicle, manoeuvre=None):
    """Errors and time series of the open-loop and PD replays of `vehicle`'s run."""
    import mujoco

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "run"
        extra = ["--manoeuvre", manoeuvre] if manoeuvre else []
        wmrmj.wmr("simulate", vehicle, *extra, "--dt", "0.01", "--out", str(folder))
        run = wmrmj.read_run(folder)
    units = [u["name"] for u in wmrmj.read_vehicle(vehicle)["unit"]]
    model = wmrmj.load(vehicle)
    layout = wmrmj.Layout(model, units)
    replays = {
        "open loop": wmrmj.replay(model, run, layout),
        "PD + feed-forward": wmrmj.replay(model, run, layout, wmrmj.Gains()),
    }
    series = {}
    for name, mj in replays.items():
        x, y, beta = (np.interp(mj["t"], run["t"], run[k]) for k in ("X", "Y", "beta"))
        series[name] = {
            "t": mj["t"],
            "path": np.hypot(mj["X"] - x, mj["Y"] - y),
            "heading": np.abs(mj["beta"] - beta),
            "slip": np.nanmax(mj["slip"], axis=1),
        }
    return {
        "vehicle": vehicle,
        "mujoco": mujoco.__version__,
        "errors": {name: wmrmj.errors(run, mj) for name, mj in replays.items()},
        "series": series,
    }


if __name__ == "__main__":
    try:
        main()
    except (RuntimeError, OSError, KeyError) as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(1)
