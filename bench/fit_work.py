#!/usr/bin/env python3
"""What a shortlist entry and a contact cost beside a moving particle, from bench_balance.

    bench/fit_work.py BALANCE_OUTPUT...

Each chunk line of bench_balance gives, per process, its own particles, its fixed ones, its
shortlist entries and contacts, and the time it computed (busy). The model is the one
Engine::work_estimate uses, with a constant per step beside it (a step's own overhead, the
same on every process, which balance cannot move):

    busy / steps = scale * (moving + entry * entries + contact * contacts) + constant

For each (entry, contact) on a grid, scale and constant are fitted by least squares; the
pairs are printed by their error (root mean square over the mean busy time per step), best
first, then the error of the estimate's first costs (one per entry on each side, contacts
free: entry 2, contact 0) and of any pair given with --costs ENTRY CONTACT. One file per
contact law: the costs differ (the general kernel's contacts cost more).
"""
import sys

import numpy as np

ENTRY = [0.1, 0.2, 0.3, 0.4, 0.5, 0.75, 1.0, 1.5, 2.0]
CONTACT = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0]


def chunks(path):
    """Rows (moving, entries, contacts) and busy ns per step, per process and chunk."""
    rows, busy = [], []
    for line in open(path):
        words = line.split()
        if not words or words[0] != "balance" or "steps" not in words:
            continue
        field = dict(zip(words, words[1:]))  # each key to the word after it
        column = lambda key: [float(x) for x in field[key].split(",")]
        steps = float(field["steps"])
        for own, fixed, entries, contacts, seconds in zip(column("particles"), column("fixed"), column("entries"),
                                                          column("contacts"), column("busy")):
            rows.append((own - fixed, entries, contacts))
            busy.append(seconds / steps * 1e9)
    return np.array(rows), np.array(busy)


def error(rows, busy, entry, contact):
    work = rows @ np.array([1.0, entry, contact])
    design = np.vstack([work, np.ones_like(work)]).T
    (scale, constant), *_ = np.linalg.lstsq(design, busy, rcond=None)
    return np.sqrt(np.mean((design @ (scale, constant) - busy) ** 2)) / np.mean(busy), scale, constant


def main(args):
    checked = {"first (entry 2, contact 0)": (2.0, 0.0)}
    if "--costs" in args:
        k = args.index("--costs")
        checked["given"] = (float(args[k + 1]), float(args[k + 2]))
        del args[k:k + 3]
    paths = args
    if not paths:
        sys.exit(__doc__)
    for path in paths:
        rows, busy = chunks(path)
        if len(busy) < 4:
            sys.exit(f"fit_work: {path}: fewer than 4 chunk lines with counts (a bench_balance output?)")
        fits = sorted((*error(rows, busy, e, c), e, c) for e in ENTRY for c in CONTACT)
        print(f"{path}: {len(busy)} process-chunks, mean busy {np.mean(busy) / 1e3:.1f} us per step")
        for err, scale, constant, e, c in fits[:8]:
            print(f"  entry {e:4.2f} contact {c:4.2f}: error {err:.3f} (scale {scale:.1f} ns, constant {constant / 1e3:.1f} us)")
        for name, (e, c) in checked.items():
            print(f"  {name} entry {e} contact {c}: error {error(rows, busy, e, c)[0]:.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
