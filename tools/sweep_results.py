"""Reading a sweep folder's results.csv (written by centridem collect), for the plotting and
comparison scripts beside this one."""
import csv
import math


def number(v):
    """A cell as a finite float, or None."""
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def read_results(folder):
    """The finished cases (status ok) of folder/results.csv, numeric cells as floats."""
    path = folder / "results.csv"
    if not path.exists():
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out = []
    for r in rows:
        if r.get("status") != "ok":
            continue
        row = dict(r)
        for k, v in r.items():
            x = number(v)
            if x is not None:
                row[k] = x
        out.append(row)
    return out


def measurement_window(r):
    """The fixed time case r was measured from, as it asked for it; None once steady (as
    collect's fits group the cases)."""
    if r.get("measurement_start") != "fixed":
        return None
    asked = r.get("measured_from_fixed_time")
    return asked if isinstance(asked, float) else r.get("steady_time")
