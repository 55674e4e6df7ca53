#!/usr/bin/env python3
"""Plots bench_balance's output: the cut planes, the work and busy-time imbalance and the cost
per particle-step over the collapse, with the planes moving (balance on) and held (off).

    python3 bench/plot_balance.py OUTPUT.txt FIGURE.png [LABEL]

LABEL (the date, commit and host of the run) goes in the title.
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def read(path):
    runs = {"on": [], "off": []}
    for line in open(path):
        words = line.split()
        if len(words) < 4 or words[0] != "balance" or words[2] != "t":
            continue
        row = dict(zip(words[2::2], words[3::2]))
        axis, _, planes = row["planes"].partition(":")
        runs[words[1]].append({
            "t": float(row["t"]),
            "planes": [float(x) for x in planes.split(",")] if planes else [],
            "axis": axis,
            "work": float(row["work_imbalance"]),
            "busy": float(row["busy_imbalance"]),
            "ns": float(row["ns_per_particle_step"]),
        })
    return runs


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    runs = read(sys.argv[1])
    fig, (top, middle, bottom) = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
    styles = {"on": ("tab:blue", "planes moving (balance on)"), "off": ("tab:red", "planes even, held (balance off)")}
    for mode, rows in runs.items():
        if not rows:
            continue
        colour, label = styles[mode]
        t = [1e3 * r["t"] for r in rows]
        for k in range(len(rows[0]["planes"])):
            top.plot(t, [r["planes"][k] for r in rows], color=colour, label=label if k == 0 else None)
        middle.plot(t, [r["work"] for r in rows], color=colour, label=f"work ({mode})")
        middle.plot(t, [r["busy"] for r in rows], color=colour, linestyle="--", label=f"busy time ({mode})")
        bottom.plot(t, [r["ns"] for r in rows], color=colour, label=label)
    axis = next((rows[0]["axis"] for rows in runs.values() if rows), "x")
    top.set_ylabel(f"cut plane, {axis} / d")
    middle.set_ylabel("most loaded / mean")
    bottom.set_ylabel("ns per particle-step")
    bottom.set_xlabel("time after the release (ms)")
    for ax in (top, middle, bottom):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    title = "Column collapse split over processes: load balance"
    if len(sys.argv) > 3:
        title += "\n" + sys.argv[3]
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=120)


if __name__ == "__main__":
    main()
