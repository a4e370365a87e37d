#!/usr/bin/env python3
"""The insertion's robustness, swept: both insertion programs (taught points, and the
compliant one that feels for the bore) over the same 200 displacements of the feeder and its
bolt, up to 0.1 in, with the success rate against the displacement drawn to one PNG (the
README's picture, docs/insertion_sweep.png).

    python scripts/sweep_insertion.py --out docs/insertion_sweep.png [--backend ray]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import aml

SCRIPTS = Path(__file__).resolve().parent


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", required=True)
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--amount", type=float, default=0.1)
    parser.add_argument("--backend", default="process")
    args = parser.parse_args()
    figure, axes = plt.subplots(figsize=(7, 4.2), dpi=120)
    for program, label in (("insert.aml", "taught points (insert.aml)"),
                           ("insert_compliant.aml", "feeling for the bore (insert_compliant.aml)")):
        rows = aml.sweep(SCRIPTS / program, jitter=("feeder,bolt", args.amount, args.runs), backend=args.backend)
        summary = rows.summary()
        print(f"{program}:\n{summary}\n")
        summary.draw(axes, label=f"{label}: {summary.ok}/{summary.runs} ok", bins=8)
    axes.set_xlabel("displacement of the feeder and its bolt (in)")
    axes.set_ylabel("runs that seated the bolt (%)")
    axes.set_ylim(-5, 112)
    axes.set_title(f"The bolt insertion over {args.runs} displaced feeders (aml.sweep)")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="center left", fontsize=8)
    figure.tight_layout()
    figure.savefig(args.out)


if __name__ == "__main__":
    main()
