"""The single-particle check (the study's Fig. 4): trajectories and radial accelerations.

Usage: /usr/bin/python3 tools/plot_single_particle.py DIR  (reads DIR/single-particle-*.csv)
"""
import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def main(out):
    out = Path(out)
    rest, counter = read(out / "single-particle-rest.csv"), read(out / "single-particle-counter.csv")
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.8))
    ax[0].plot(rest["x"], rest["y"], "C0-", label="(a) started at rest")
    ax[0].plot(counter["x"], counter["y"], "C1-", label="(b) u0 = omega r0 against the rotation")
    ax[0].plot([-0.1, 0.1, 0.1, -0.1, -0.1], [-0.1, -0.1, 0.1, 0.1, -0.1], "k-", lw=1)
    ax[0].plot([0], [0], "k+")
    ax[0].set_aspect("equal")
    ax[0].set_xticks([-0.1, -0.05, 0, 0.05, 0.1])
    ax[0].set_xlabel("x (m)")
    ax[0].set_ylabel("y (m)")
    ax[0].legend(fontsize=8, loc="lower left")
    ax[1].plot(rest["t"], rest["a_cf_r"], "C0-", label="(a) a_cf,r")
    ax[1].plot(rest["t"], rest["a_co_r"], "C0--", label="(a) a_co,r")
    ax[1].plot(counter["t"], counter["a_cf_r"], "C1-", label="(b) a_cf,r")
    ax[1].plot(counter["t"], counter["a_co_r"], "C1--", label="(b) a_co,r")
    ax[1].set_xlim(0, max(rest["t"]))
    ax[1].set_xlabel("t (s)")
    ax[1].set_ylabel("radial acceleration / (omega^2 r0)")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "single-particle.png", dpi=110)


if __name__ == "__main__":
    main(sys.argv[1])
