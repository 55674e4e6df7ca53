"""Our numbers beside the reference study's, as a Markdown table, from a sweep folder.

Usage: /usr/bin/python3 tools/compare_study.py SWEEP_DIR
Reads SWEEP_DIR/results.csv and exponents.json (written by centridem collect) and writes
SWEEP_DIR/comparison.md (also printed; centridem collect runs it after the figures): one
row per quantity the study reports: our value with its error bar, the study's value, and how
many finished cases the row rests on. A quantity whose cases have not run yet says so.
Error bars: a case's own block-average standard error; over several cases, the mean and the
standard deviation of the cases; an exponent's standard error from its fit.
"""
import json
import math
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sweep_results import measurement_window, read_results  # noqa: E402


def spread(rows, key):
    """Over several cases the mean +/- their standard deviation; one case with its own error."""
    have = [r for r in rows if isinstance(r.get(key), float)]
    if not have:
        return None
    if len(have) == 1:
        return with_error(have[0], key)
    values = [r[key] for r in have]
    return f"{statistics.mean(values):.4g} +/- {statistics.stdev(values):.2g} (sd of {len(values)} cases)"


def cases(n, what="cases"):
    return f"{n} {what[:-1] if n == 1 else what}"


def with_error(r, key, digits=4):
    v, e = r.get(key), r.get(key + "_error")
    if not isinstance(v, float):
        return None
    return f"{v:.{digits}g} +/- {e:.2g}" if isinstance(e, float) else f"{v:.{digits}g}"


def exponent_text(f):
    err = f.get("error") if f.get("error") is not None else f.get("error_from_points")
    return f"{f['exponent']:.3f}" + (f" +/- {err:.3f}" if err is not None else " (2 points, no error bar)")


def slope(x, y):
    """Least-squares slope of y on x and its standard error from the residuals."""
    n = len(x)
    mx, my = sum(x) / n, sum(y) / n
    sxx = sum((a - mx) ** 2 for a in x)
    b = sum((a - mx) * (c - my) for a, c in zip(x, y)) / sxx
    res = sum((c - my - b * (a - mx)) ** 2 for a, c in zip(x, y))
    return b, math.sqrt(res / (n - 2) / sxx) if n > 2 else float("nan")


def same_fit_group(r, f):
    """Whether case r is one of the cases behind exponent fit f: its scenario, radius and
    measurement window (once steady, or from one fixed time)."""
    fixed = measurement_window(r)
    return (r.get("scenario") == f["scenario"] and isinstance(r.get("N"), float)
            and (f["scenario"] == "Ng" or r.get("log_R_over_H0") == f.get("log_R_over_H0"))
            and fixed == f.get("measured_from_fixed_time"))


def exponent_of(rows, f, key):
    """The exponent of `key` against N over the cases of fit f (its scenario and radius), with
    its standard error from the residuals."""
    same = [r for r in rows if same_fit_group(r, f) and isinstance(r.get(key), float) and r[key] > 0]
    if len(same) < 3:
        return "needs 3 or more values of N"
    b, err = slope([math.log(r["N"]) for r in same], [math.log(r[key]) for r in same])
    return f"{b:.3f} +/- {err:.3f}"


def case_table(folder, rows):
    """One line per finished case: how it started, when it became steady, its headline numbers."""
    manifest = folder / "sweep.json"
    start = {}
    if manifest.exists():
        start = {c["name"]: c.get("start_from") or "rest" for c in json.loads(manifest.read_text()).get("cases", [])}
    lines = ["| case | started from | steady at (s of flow) | flow (s) | wall (min) | u(h) (m/s) | mu_eff | "
             "f_b/(m N g) | phi* | h/d | I_fit |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        def cell(key, digits=4):
            return with_error(r, key, digits) or "-"
        t0 = f"{r['steady_time']:.3g}" if isinstance(r.get("steady_time"), float) else "-"
        if r.get("measurement_start") == "fixed":
            steady = f"not checked (measured from {t0}, fixed)"
        elif r.get("steady") == "true":
            steady = t0
        else:
            steady = "never (measured at the budget's end)"
        wall = f"{r['wall_time'] / 60:.0f}" if isinstance(r.get("wall_time"), float) else "-"
        lines.append(f"| {r['case']} | {start.get(r['case'], '-')} | {steady} | {r.get('flow_time', 0):.3g} | {wall} | "
                     f"{cell('surface_velocity')} | {cell('mu_eff')} | {cell('basal_force_ratio')} | {cell('phi_star')} | "
                     f"{cell('flow_height_d')} | {cell('I_fit')} |")
    return "\n".join(lines) + "\n"


def sigmas(r, key, expected_key):
    """How many of its standard errors a measured value lies from what the balance expects."""
    v, e, x = r.get(key), r.get(key + "_error"), r.get(expected_key)
    if not all(isinstance(a, float) for a in (v, e, x)) or e <= 0:
        return "-"
    return f"{(v - x) / e:+.1f}"


def steadiness_table(rows):
    """Per case: the top layer's drift over the measurement, and the measured basal force
    beside what the steady momentum balance asks (the body force at the centre of mass)."""
    lines = ["| case | drift of u while measured (%) | f_b/(m N g) | balance | (sigmas) | mu_eff | balance | (sigmas) |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        drift, drift_error = r.get("surface_velocity_drift"), r.get("surface_velocity_drift_error")
        drift = f"{100 * drift:+.2f} +/- {100 * drift_error:.2f}" if isinstance(drift, float) and isinstance(drift_error, float) \
            else "-"
        source = " (p)" if r.get("body_force_source") == "profiles" else ""

        def num(key, digits=5):
            return f"{r[key]:.{digits}g}" if isinstance(r.get(key), float) else "-"
        lines.append(f"| {r['case']} | {drift} | {with_error(r, 'basal_force_ratio', 5) or '-'} | {num('body_force_ratio')}{source} | "
                     f"{sigmas(r, 'basal_force_ratio', 'body_force_ratio')} | {with_error(r, 'mu_eff', 4) or '-'} | "
                     f"{num('mu_body', 4)}{source} | {sigmas(r, 'mu_eff', 'mu_body')} |")
    return ("\n".join(lines) + "\n\nDrift: the relative change of the top layer's velocity over the measurement, from a line "
            "through 10 block means. Balance: the body force on the flowing mass at its centre of mass, which a steady "
            "flow's basal force equals; (p): taken from profiles.csv for a case run before the runs measured it, which "
            "puts it up to ~0.1% high with Coriolis (docs/outputs.md).\n")


def main(folder):
    folder = Path(folder)
    rows = read_results(folder)
    if len({measurement_window(r) for r in rows}) > 1:
        print(f"{folder}: its cases were measured over several windows; comparison.md sets one value per case "
              "beside the study's (for the article's protocol: tools/protocol_study.py)", file=sys.stderr)
        return 2
    expo = json.loads((folder / "exponents.json").read_text()) if (folder / "exponents.json").exists() else {}
    ng = sorted((r for r in rows if r.get("scenario") == "Ng"), key=lambda r: r["N"])
    rot = [r for r in rows if r.get("scenario") in ("centrifugal", "centrifugal+coriolis")]
    cor = [r for r in rows if r.get("scenario") == "centrifugal+coriolis"]
    out = []

    def row(quantity, ours, study, basis):
        out.append(f"| {quantity} | {ours if ours is not None else 'not run yet'} | {study} | {basis} |")

    row("phi*, Ng", spread(ng, "phi_star"), "0.57", cases(len(ng), "Ng cases"))
    row("h / d, Ng", spread(ng, "flow_height_d"), "about 36-37", cases(len(ng), "Ng cases"))
    n1 = [r for r in ng if r["N"] == 1.0]
    # The study gives I at N = 1 without naming the scenario it is read from: it is set beside
    # each of ours. It fits its Eq. 6 without Coriolis and its printed Eq. 16 (our `article`
    # model) with it, so those fits are the like-with-like ones. Its u* has phi in Eq. 9 and
    # not in the captions of its Figs. 9-10, so each I is also given with the captions' u*
    # (collect's *_u_star_without_phi columns, theory::inertial_number_with_u_star_without_phi).
    study_i1 = "about 0.08 (scenario not stated)"
    at_n1 = {"Ng": n1[0] if n1 else None}
    for scenario in ("centrifugal", "centrifugal+coriolis"):
        rows_n1 = [r for r in rot if r["scenario"] == scenario and r["N"] == 1.0 and isinstance(r.get("log_R_over_H0"), float)]
        at_n1[scenario] = max(rows_n1, key=lambda r: r["log_R_over_H0"]) if rows_n1 else None
    fits_n1 = [("Ng", "Bagnold fit", "I_fit"), ("centrifugal", "Bagnold fit", "I_fit"),
               ("centrifugal+coriolis", "local model fit", "fit_local_I"),
               ("centrifugal+coriolis", "the study's printed form (article) fit", "fit_article_I")]
    for scenario, fit, key in fits_n1:
        r = at_n1[scenario]
        where = "" if scenario == "Ng" else ", largest radius"
        basis = r["case"] if r else "-"
        row(f"I at N = 1, {scenario}{where}, {fit}, u* of Eq. 9 (with phi)", with_error(r, key) if r else None, study_i1, basis)
        row(f"I at N = 1, {scenario}{where}, {fit}, u* of Figs. 9-10 (without phi)",
            with_error(r, key + "_u_star_without_phi") if r else None, study_i1, basis)
    row("mu_eff, Ng", spread(ng, "mu_eff"), f"tan 24 deg = {math.tan(math.radians(24)):.4f}", cases(len(ng), "Ng cases"))
    row("f_b / (m N g), Ng", spread(ng, "basal_force_ratio"), "1", cases(len(ng), "Ng cases"))
    for quantity, label, study in [("I_fit", "I ~ N^a", "1/6 = 0.167"), ("surface_velocity", "u(h) ~ N^b", "2/3 = 0.667")]:
        for f in expo.get("fits", []):
            if f.get("quantity") == quantity and f.get("largest_R"):
                where = f["scenario"] + (f", log(R/H0) = {f['log_R_over_H0']:g}" if f.get("log_R_over_H0") is not None else "")
                if f.get("measured_from_fixed_time") is not None:
                    where += f", measured from {f['measured_from_fixed_time']:g} s of flow (fixed)"
                row(f"{label}, {where}", exponent_text(f), study, cases(f['n'], "values of N"))
                if quantity == "I_fit":
                    row(f"{label}, {where}, u* without phi", exponent_of(rows, f, "I_fit_u_star_without_phi"), study,
                        cases(f['n'], "values of N"))
                if quantity == "I_fit" and f["scenario"] == "centrifugal+coriolis":
                    row(f"{label}, {where}, the study's printed form (article) fit", exponent_of(
                        rows, f, "fit_article_I"), study, cases(f['n'], "values of N"))
        if not any(f.get("quantity") == quantity and f.get("largest_R") for f in expo.get("fits", [])):
            row(label, None, study, "needs 2 or more N in a scenario")
    small = [r for r in rot if isinstance(r.get("R_over_h"), float) and r["R_over_h"] < 30]
    row("a_cf direction, box ends, R/h ~ 20 (deg)", spread(small, "acf_deviation_deg"), "0.7",
        "theory on each case's R, h and box length")
    large = [r for r in rot if isinstance(r.get("R_over_h"), float) and r["R_over_h"] >= 50]
    worst = max((r["acf_deviation_deg"] for r in large if isinstance(r.get("acf_deviation_deg"), float)), default=None)
    row("a_cf direction, box ends, R/h >= 50 (deg, largest)", f"{worst:.3g}" if worst is not None else None, "< 0.3",
        cases(len(large)))
    worst = max((r["acf_change_along_flume"] for r in large if isinstance(r.get("acf_change_along_flume"), float)),
                default=None)
    row("change of the magnitude of a_cf along the box, R/h >= 50 (largest)", f"{100 * worst:.3g}%" if worst is not None else None,
        "< 0.5%", cases(len(large)))
    decay = expo.get("delta_u_decay", [])
    for f in decay:
        row(f"Coriolis slow-down delta_u/u* ~ (R/h)^e, N = {f['N']:g}", exponent_text(f),
            "-0.3 measured; -0.5 at constant I", cases(f['n'], "radii"))
    if not decay:
        row("Coriolis slow-down delta_u/u* ~ (R/h)^e", None, "-0.3 measured; -0.5 at constant I",
            "needs centrifugal and Coriolis cases at 2 or more radii")
    for model in ["local", "article", "column"]:
        key = f"fit_{model}_r2"
        row(f"profile fit R^2, {model} model, Coriolis cases", spread(cor, key), "the study fits its printed form (article)",
            cases(len([r for r in cor if isinstance(r.get(key), float)])))
    table = "\n".join(["| quantity | centridem | the study | from |", "|---|---|---|---|"] + out) + "\n"
    table += "\n" + case_table(folder, rows)
    table += "\n" + steadiness_table(rows)
    (folder / "comparison.md").write_text(
        "<!-- written by tools/compare_study.py from results.csv and exponents.json; do not edit -->\n" + table)
    print(table, end="")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1]))
