#!/usr/bin/env python3
"""The bolt insertion task from Python: run it on the simulated RS-1 with a trace, read the
trace back, and plot the finger forces (and the wrist's FZ) with matplotlib.

    pip install aml matplotlib        # the wheel built by scripts/test, see the README
    python scripts/insert_forces.py --out forces.png

Without --out the figure opens in a window.
"""

from __future__ import annotations

import argparse
import io
import sys
import tempfile
from pathlib import Path

import aml

HERE = Path(__file__).resolve().parent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, help="write the figure to this PNG instead of showing it")
    parser.add_argument("--trace", type=Path, help="keep the trace here (default: a temporary file)")
    parser.add_argument("--world", type=Path, help="another world file (see robots/workcell.toml)")
    args = parser.parse_args()

    import matplotlib

    if args.out:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with tempfile.TemporaryDirectory() as scratch:
        trace_path = args.trace or Path(scratch) / "insert.mcap"
        output = io.StringIO()
        with aml.Shell(world=args.world, trace=trace_path, output=output) as shell:
            try:
                shell.run_file(HERE / "insert.aml")
            except aml.AmlRuntimeError as error:
                print(error, file=sys.stderr)
            bolt = shell.objects()["bolt"]
        print(output.getvalue(), end="")
        x, y, z = bolt.position
        print(f"bolt at ({x:.3f}, {y:.3f}, {z:.3f}) in")

        trace = aml.read_trace(trace_path)

    t = trace.sensors.t
    fig, (fingers, wrist) = plt.subplots(2, 1, sharex=True, figsize=(10, 6))
    for name, label in (("SLP", "left pinch"), ("SRP", "right pinch"), ("SLT", "left tip"), ("SRT", "right tip")):
        fingers.plot(t, trace.sensor(name), label=f"{name} ({label})", linewidth=1)
    fingers.set_ylabel("finger force (ozf)")
    fingers.legend(loc="upper left", fontsize="small")
    wrist.plot(t, trace.sensor("FZ"), color="black", linewidth=1, label="FZ (wrist)")
    wrist.set_ylabel("wrist force (ozf)")
    wrist.set_xlabel("simulated time (s)")
    for trip in trace.monitor:
        for axis in (fingers, wrist):
            axis.axvline(trip["t"], color="red", linewidth=0.8, alpha=0.6)
        label = f" {trip['sensor']} = {trip['value']:.1f} trips"
        fingers.annotate(label, (trip["t"], 0.97), xycoords=("data", "axes fraction"), va="top", fontsize="small", color="red")
    wrist.legend(loc="upper left", fontsize="small")
    fig.suptitle(f"Bolt insertion on the simulated RS-1 ({trace.end_time:.2f} s, {len(trace.monitor)} monitor trips)")
    fig.tight_layout()
    if args.out:
        fig.savefig(args.out, dpi=100)
        print(f"wrote {args.out}")
    else:
        plt.show()
    return 0


if __name__ == "__main__":
    sys.exit(main())
