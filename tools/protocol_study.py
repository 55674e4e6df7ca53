"""The article's protocol beside the steady cases: I(N) and u(h)(N) measured from rest over fixed
windows of flow, against the same quantities once steady, with their exponents.

Usage: /usr/bin/python3 tools/protocol_study.py PROTOCOL_DIR STEADY_DIR
  PROTOCOL_DIR  the sweep of examples/paper/sweep-protocol.toml (docs/results/paper-protocol)
  STEADY_DIR    the study's matrix at steady state (docs/results/paper)
Writes PROTOCOL_DIR/protocol.md (also printed) and PROTOCOL_DIR/figures/protocol_inertial_number.png.
Exponents come from each sweep's exponents.json (written by centridem collect: one fit per
scenario, radius and measurement window); the article-form exponents with Coriolis from the
same least squares over the cases' fit_article_I (compare_study.py). Error bars: a case's own
block-average standard error; an exponent's standard error of the slope from the scatter.
"""
import datetime
import json
import math
import platform
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare_study import exponent_of, exponent_text, slope, with_error  # noqa: E402
from matplotlib.ticker import FormatStrFormatter, NullFormatter  # noqa: E402
from sweep_results import measurement_window, read_results  # noqa: E402

N_VALUES = [1, 2, 5, 10, 20, 50]
LARGEST_LOG_R = 7.0
# The article's statements (its section on the inertial number and its conclusions): I about 0.08
# at N = 1, growing as N^(1/6); u(h) as N^(2/3).
STUDY_I_AT_1, STUDY_I_EXPONENT, STUDY_U_EXPONENT = 0.08, 1 / 6, 2 / 3
FIELDS = [("Ng", "uniform N g", "I_fit", "Bagnold fit"),
          ("centrifugal+coriolis", f"centrifugal + Coriolis, log(R/H0) = {LARGEST_LOG_R:g}", "fit_article_I",
           "fit of the article's printed form")]


def in_field(r, scenario):
    return r.get("scenario") == scenario and (scenario == "Ng" or r.get("log_R_over_H0") == LARGEST_LOG_R)


def series(rows, scenario):
    """{window: {N: row}}: window None for the steady cases, else the fixed time the cases
    were measured from (as they asked for it)."""
    out = {}
    for r in rows:
        if in_field(r, scenario) and isinstance(r.get("N"), float):
            out.setdefault(measurement_window(r), {})[r["N"]] = r
    return out


def label(window, cases):
    """The window as measured: from the first sample at or after the time asked for to the end."""
    if window is None:
        return "steady (detected)"
    r = next(iter(cases.values()))
    return f"from rest, [{r['steady_time']:.3f}, {r['flow_time']:.3f}] s"


def ordered(data):
    return sorted(data, key=lambda w: (w is not None, w or 0.0))


def exponent_fits(expo, scenario, quantity):
    """{window start or None: fit} of one quantity at the field's largest radius."""
    out = {}
    for f in expo.get("fits", []):
        if f.get("quantity") == quantity and f.get("scenario") == scenario and (
                scenario == "Ng" or f.get("log_R_over_H0") == LARGEST_LOG_R):
            out[f.get("measured_from_fixed_time")] = f
    return out


def tables(steady_rows, protocol_rows, steady_expo, protocol_expo):
    lines = []
    for scenario, title, i_key, i_fit in FIELDS:
        data = series(steady_rows, scenario)
        data.update(series(protocol_rows, scenario))
        windows = ordered(data)
        labels = [label(w, data[w]) for w in windows]
        lines += [f"### {title}", "", f"I: {i_fit}; u(h): mean down-slope velocity of the top slab band [h - d, h]; "
                  "drift: the top layer's velocity's relative change over the window.", ""]
        lines.append("| N | " + " | ".join(f"I, {s}" for s in labels) + " | " +
                     " | ".join(f"u(h) (m/s), {s}" for s in labels) + " | " +
                     " | ".join(f"drift (%), {s}" for s in labels) + " |")
        lines.append("|---" * (1 + 3 * len(labels)) + "|")
        for n in N_VALUES:
            cells = [f"{n:g}"]
            for key in (i_key, "surface_velocity"):
                for w in windows:
                    r = data[w].get(float(n))
                    cells.append((with_error(r, key) or "-") if r else "not run yet")
            for w in windows:
                r = data[w].get(float(n))
                d, e = (r.get("surface_velocity_drift"), r.get("surface_velocity_drift_error")) if r else (None, None)
                cells.append(f"{100 * d:+.1f} +/- {100 * e:.1f}" if isinstance(d, float) and isinstance(e, float) else "-")
            lines.append("| " + " | ".join(cells) + " |")
        lines += ["", f"Exponents over N ({title}; the article: I ~ N^{STUDY_I_EXPONENT:.3f}, "
                  f"u(h) ~ N^{STUDY_U_EXPONENT:.3f}):", "",
                  "| measured | I ~ N^a | u(h) ~ N^b | from |", "|---|---|---|---|"]
        for w, s in zip(windows, labels):
            expo = steady_expo if w is None else protocol_expo
            rows = steady_rows if w is None else protocol_rows
            i_fit = exponent_fits(expo, scenario, "I_fit").get(w)
            u_fit = exponent_fits(expo, scenario, "surface_velocity").get(w)
            if i_key == "I_fit":
                a = exponent_text(i_fit) if i_fit else "needs 2 or more N"
            else:
                a = exponent_of(rows, i_fit, i_key) if i_fit else "needs 3 or more N"
            b = exponent_text(u_fit) if u_fit else "needs 2 or more N"
            n = len(data[w])
            lines.append(f"| {s} | {a} | {b} | {n} value{'' if n == 1 else 's'} of N |")
            if w is not None and 2 < n < len(data[None]):
                # The steady flows over the same N as the window, so that both rest on the same points.
                same = [data[None][k] for k in sorted(data[w]) if k in data[None]]
                fit = [steady_exponent(same, key) for key in (i_key, "surface_velocity")]
                lines.append(f"| steady, at the same {len(same)} N ({', '.join(f'{k:g}' for k in sorted(data[w]))}) "
                             f"| {fit[0]} | {fit[1]} | the matrix |")
        lines.append("")
    return "\n".join(lines)


def steady_exponent(rows, key):
    """Least-squares exponent of key against N over the given cases, with its standard error."""
    pts = [(r["N"], r[key]) for r in rows if isinstance(r.get(key), float) and r[key] > 0]
    if len(pts) < 3:
        return "needs 3 or more N"
    b, err = slope([math.log(n) for n, _ in pts], [math.log(v) for _, v in pts])
    return f"{b:.3f} +/- {err:.3f}"


def stamp(rows):
    commits = sorted({r.get("git_commit") for r in rows if isinstance(r.get("git_commit"), str) and r.get("git_commit")})
    cpu = platform.machine()
    try:
        models = [line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                  if line.startswith("model name")]
        cpu = f"{models[0]}, {len(models)} vCPUs" if models else cpu
    except OSError:
        pass
    return (f"{datetime.date.today().isoformat()}, cases run by commit(s) {', '.join(c[:12] for c in commits) or '-'}, "
            f"plotted on {platform.node() or 'a host'} ({cpu})")


def figure(steady_rows, protocol_rows, path):
    fig, axes = plt.subplots(1, len(FIELDS), figsize=(11, 4.3), sharey=True)
    markers = {"steady (detected)": ("o", "k")}
    palette = ["tab:red", "tab:blue", "tab:green", "tab:purple"]
    for ax, (scenario, title, i_key, i_fit) in zip(axes, FIELDS):
        data = series(steady_rows, scenario)
        data.update(series(protocol_rows, scenario))
        for k, w in enumerate(ordered(data)):
            s = label(w, data[w])
            pts = sorted((n, r[i_key], r.get(i_key + "_error") or 0.0) for n, r in data[w].items()
                         if isinstance(r.get(i_key), float))
            if not pts:
                continue
            marker, colour = markers.get(s, ("s", palette[k % len(palette)]))
            ax.errorbar([p[0] for p in pts], [p[1] for p in pts], yerr=[p[2] for p in pts], marker=marker, color=colour,
                        linestyle="-", capsize=3, label=s)
        ns = [1, 50]
        ax.plot(ns, [STUDY_I_AT_1 * n ** STUDY_I_EXPONENT for n in ns], "k--", lw=1,
                label=f"the article: {STUDY_I_AT_1:g} N^(1/6) (its text)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(N_VALUES)
        ax.set_xticklabels([f"{n:g}" for n in N_VALUES])
        ax.minorticks_off()
        ax.set_xlabel("N")
        ax.set_title(f"{title}\nI from the {i_fit}", fontsize=9)
        ax.legend(fontsize=7)
    lo, hi = axes[0].get_ylim()
    for ax in axes:  # plain numbers: the range is within a decade, where a log axis labels none
        ax.set_yticks([t for t in (0.02, 0.03, 0.04, 0.05, 0.06, 0.08, 0.1, 0.12, 0.15, 0.2, 0.25, 0.3) if lo <= t <= hi])
        ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_ylim(lo, hi)
    axes[0].set_ylabel("inertial number I")
    fig.suptitle("The article's protocol (from rest, fixed windows) against the steady flows", fontsize=10)
    fig.text(0.99, 0.005, stamp(protocol_rows), ha="right", va="bottom", fontsize=6, color="grey")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(protocol_dir, steady_dir):
    protocol_dir, steady_dir = Path(protocol_dir), Path(steady_dir)
    steady_rows, protocol_rows = read_results(steady_dir), read_results(protocol_dir)

    def exponents(folder):
        f = folder / "exponents.json"
        return json.loads(f.read_text()) if f.exists() else {}

    text = ("<!-- written by tools/protocol_study.py from both sweeps' results.csv and exponents.json; "
            "do not edit -->\n" + tables(steady_rows, protocol_rows, exponents(steady_dir), exponents(protocol_dir)))
    (protocol_dir / "protocol.md").write_text(text)
    figure(steady_rows, protocol_rows, protocol_dir / "figures" / "protocol_inertial_number.png")
    print(text, end="")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
