#!/usr/bin/env python3
"""The reproduction report, generated from the committed study results.

    tools/report.py [--results results] [--template docs/reproduction.in.md]
                    [--out docs/reproduction.md] [--figures docs/figures]
                    [--fibershear build/release/fibershear] [--check]

Reads every study under RESULTS (one folder per sweep, as `fibershear sweep --results` writes:
POINT/{case.toml,config.toml,log.txt,timeseries.csv,summary.json}), computes the calibration of
the friction load scale and the studies' fits, and fills TEMPLATE: `{{name}}` is a number or a
sentence computed here, `{{table:name}}` a Markdown table. Figures (gnuplot, PNG) go to FIGURES.
No number in the output is typed by hand: they all come from the summaries and from the
paper's reported fits in docs/reference/. The studies' power-law and Maron-Pierce fits are
`fibershear fit --json` on each group's points (the executable: --fibershear, $FIBERSHEAR,
build/release/fibershear or PATH; needed only once a study has three points to fit). A placeholder this script does not know is an error.
--check writes nothing but fails (exit 1) on an unknown placeholder, an unreadable result, or
an OUT that differs from what the results give (a report not regenerated after new results).

The calibration (docs/design.md section 4 point 5): with the rate-independent Hertz
stiffness, Gamma and the load-scale factor c enter only as Gamma / c, so the runs at c = 1 over
Gamma = 1e-4 ... 1e3 are one curve eta_r(Gamma / c). The paper's eta_r = k Gamma^-m at phi 0.10
over Gamma = 1 ... 1000 is compared with that curve read at Gamma / c (monotone cubic interpolation,
PCHIP, of log eta_r in log Gamma), and c is the value that minimises the squared misfit of log eta_r at
Gamma = 1, 10, 100, 1000. Its uncertainty comes from refitting with every point's eta_r drawn
from a normal distribution of its standard error (fixed seed, 400 draws).
Standard library only (plus gnuplot for the figures, skipped with a note when absent).
"""
import argparse
import csv
import json
import math
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile

PAPER_GAMMAS = [1.0, 10.0, 100.0, 1000.0]


# ---------------------------------------------------------------------------------------------
# Reading results


def read_points(study_dir, status="done"):
    """The points of one stored sweep whose summary.json has this status ("done": finished;
    "instability": stopped on one), sorted by directory name."""
    points = []
    if not os.path.isdir(study_dir):
        return points
    for name in sorted(os.listdir(study_dir)):
        path = os.path.join(study_dir, name)
        summary_path = os.path.join(path, "summary.json")
        if not name.startswith("point_") or not os.path.isfile(summary_path):
            continue
        with open(summary_path) as f:
            summary = json.load(f)
        if summary.get("status") != status:
            continue
        points.append({"dir": name, "path": path, "summary": summary,
                       "core_hours": core_hours(path, summary)})
    return points


def is_reused(point_dir):
    """Whether a sweep took this point from another study (`--reuse`: its log's 'reused:'
    line), where the same point is stored as well."""
    log = os.path.join(point_dir, "log.txt")
    if os.path.isfile(log):
        with open(log) as f:
            return any(" reused: finished as " in line for line in f)
    return False


def core_hours(point_dir, summary):
    """Hours of one core over every attempt of a point: log.txt has one 'S s in all' line per
    attempt (a sweep point runs on one thread); else summary.json's wall_seconds. A point that
    a sweep took from another study (`--reuse`, its log's 'reused:' line) cost nothing here."""
    if is_reused(point_dir):
        return 0.0  # copied from another study (sweep --reuse): counted there
    total = 0.0
    log = os.path.join(point_dir, "log.txt")
    if os.path.isfile(log):
        with open(log) as f:
            for line in f:
                m = re.search(r"done: .* ([0-9.eE+-]+) s in all", line)
                if m:
                    total += float(m.group(1))
    if total <= 0.0:
        total = summary.get("wall_seconds", 0.0)
    threads = 1
    return total * threads / 3600.0


# Keys added after a point may have run: an older build's summary lacks them, and its run
# had their default.
ADDED_KEY_DEFAULTS = {"contact.load_scale": 1.0, "coupling.substeps": 1}


def param(point, dotted):
    node = point["summary"]["parameters"]
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            if dotted in ADDED_KEY_DEFAULTS:
                return ADDED_KEY_DEFAULTS[dotted]
            raise KeyError("%s: no parameter %s" % (point["dir"], dotted))
        node = node[part]
    return node


def param_or(point, dotted, default=None):
    """param, or `default` where the point's summary lacks the key."""
    try:
        return param(point, dotted)
    except KeyError:
        return default


def average(point, name):
    """(mean, stderr, drifting) of an averaged column, or None."""
    entry = point["summary"].get("averages", {}).get(name)
    if not isinstance(entry, dict) or entry.get("mean") is None:
        return None
    return entry["mean"], entry.get("stderr") or 0.0, bool(entry.get("drifting"))


def largest_distance(a, b, names):
    """(distance, name): the largest |difference| between two points' averages over `names`,
    in combined standard errors; None when no name has both."""
    ratios = []
    for n in names:
        x, y = average(a, n), average(b, n)
        if x and y:
            err = math.hypot(x[1], y[1])
            ratios.append((abs(x[0] - y[0]) / err if err > 0 else math.inf, n))
    return max(ratios) if ratios else None


def series_mean(point, name, start, end, batches=5):
    """(mean, stderr, False) of a timeseries.csv column over start <= strain <= end, the error
    from the means of `batches` consecutive batches (each longer than the correlation time
    when the window is long); None without rows."""
    path = os.path.join(point["path"], "timeseries.csv")
    if not os.path.isfile(path):
        return None
    with open(path) as f:
        rows = [r for r in csv.DictReader(f) if r.get(name) not in (None, "")]
    values = [float(r[name]) for r in rows if start <= float(r["strain"]) <= end]
    if len(values) < batches:
        return None
    size = len(values) // batches
    means = [sum(values[i * size:(i + 1) * size]) / size for i in range(batches)]
    mean = sum(values) / len(values)
    spread = math.sqrt(sum((x - sum(means) / batches) ** 2 for x in means) / (batches - 1))
    return mean, spread / math.sqrt(batches), False


# Student's t at two-sided p = 0.01 for 1 to 10 degrees of freedom (the drift test's level,
# as the code's own trend test: rheology/Averaging.hpp).
T_01 = [63.657, 9.925, 5.841, 4.604, 4.032, 3.707, 3.499, 3.355, 3.250, 3.169]


def batch_drift(point, name="eta_r", batches=5):
    """The drift test on `batches` consecutive batch means of a timeseries.csv column over the
    point's averaging window (summary.json's averaging.from to its final strain): the slope of
    a straight line through the batch means, against zero with Student's t at p = 0.01
    (batches - 2 degrees of freedom). For windows whose blocking keeps fewer blocks than the
    code's own trend test needs. (t, drifting), or None without the rows."""
    start = point["summary"].get("averaging", {}).get("from")
    end = point["summary"].get("strain")
    path = os.path.join(point["path"], "timeseries.csv")
    if start is None or end is None or not os.path.isfile(path):
        return None
    with open(path) as f:
        values = [float(r[name]) for r in csv.DictReader(f)
                  if r.get(name) not in (None, "") and start - 1e-9 <= float(r["strain"]) <= end]
    if len(values) < 2 * batches:
        return None
    size = len(values) // batches
    means = [sum(values[i * size:(i + 1) * size]) / size for i in range(batches)]
    xm = (batches - 1) / 2.0
    sxx = sum((i - xm) ** 2 for i in range(batches))
    ym = sum(means) / batches
    slope = sum((i - xm) * (y - ym) for i, y in enumerate(means)) / sxx
    residual = sum((y - ym - slope * (i - xm)) ** 2 for i, y in enumerate(means))
    se = math.sqrt(residual / (batches - 2) / sxx)
    t = slope / se if se > 0 else (0.0 if slope == 0 else math.inf)
    return t, abs(t) > T_01[batches - 3]


def read_reference(path):
    with open(path) as f:
        rows = [line for line in f if not line.startswith("#")]
    return list(csv.DictReader(rows))


# ---------------------------------------------------------------------------------------------
# Calibration


def pchip_slopes(h, delta):
    """Fritsch-Carlson slopes of the monotone piecewise cubic Hermite interpolant (PCHIP)."""
    n = len(delta) + 1
    d = [0.0] * n
    for i in range(1, n - 1):
        if delta[i - 1] * delta[i] > 0:
            w1 = 2 * h[i] + h[i - 1]
            w2 = h[i] + 2 * h[i - 1]
            d[i] = (w1 + w2) / (w1 / delta[i - 1] + w2 / delta[i])
    for end, (i, j) in ((0, (0, 1)), (n - 1, (n - 2, n - 3))):
        if n == 2:
            d[end] = delta[0]
            continue
        hi, hj = h[i], h[j] if j >= 0 else h[i]
        di, dj = delta[i], delta[j]
        slope = ((2 * hi + hj) * di - hi * dj) / (hi + hj)
        if slope * di <= 0:
            slope = 0.0
        elif di * dj <= 0 and abs(slope) > 3 * abs(di):
            slope = 3 * di
        d[end] = slope
    return d


def interpolate_loglog(xs, ys, x):
    """log y against log x by PCHIP (smooth and monotone between the points, so that the
    calibration's misfit has no kinks at the points); None outside [xs[0], xs[-1]]."""
    if x < xs[0] * (1 - 1e-12) or x > xs[-1] * (1 + 1e-12):
        return None
    lx = [math.log(v) for v in xs]
    ly = [math.log(v) for v in ys]
    t = min(max(math.log(x), lx[0]), lx[-1])
    h = [lx[i + 1] - lx[i] for i in range(len(lx) - 1)]
    delta = [(ly[i + 1] - ly[i]) / h[i] for i in range(len(h))]
    d = pchip_slopes(h, delta)
    i = max(k for k in range(len(h)) if lx[k] <= t) if t < lx[-1] else len(h) - 1
    s = (t - lx[i]) / h[i]
    h00 = (1 + 2 * s) * (1 - s) ** 2
    h10 = s * (1 - s) ** 2
    h01 = s * s * (3 - 2 * s)
    h11 = s * s * (s - 1)
    return math.exp(h00 * ly[i] + h10 * h[i] * d[i] + h01 * ly[i + 1] + h11 * h[i] * d[i + 1])


def interpolate_loglin(xs, ys, x):
    """Linear interpolation of y in log x (for quantities that may be small or zero)."""
    if x < xs[0] * (1 - 1e-12) or x > xs[-1] * (1 + 1e-12):
        return None
    lx = min(max(math.log(x), math.log(xs[0])), math.log(xs[-1]))
    for i in range(len(xs) - 1):
        a, b = math.log(xs[i]), math.log(xs[i + 1])
        if a <= lx <= b:
            t = (lx - a) / (b - a) if b > a else 0.0
            return (1 - t) * ys[i] + t * ys[i + 1]
    return ys[-1]


def misfit(xs, ys, k, m, c):
    """Sum over the paper's Gammas of (log eta_code(Gamma/c) - log(k Gamma^-m))^2, or None
    when a Gamma / c falls outside the curve."""
    total = 0.0
    for g in PAPER_GAMMAS:
        e = interpolate_loglog(xs, ys, g / c)
        if e is None:
            return None
        total += (math.log(e) - math.log(k * g ** -m)) ** 2
    return total


def fit_load_scale(xs, ys, k, m):
    """The c in [Gamma_max / x_max, Gamma_min / x_min] that minimises misfit: a grid in log c,
    then golden-section refinement around the best grid point. (c, misfit), or None."""
    lo = math.log(PAPER_GAMMAS[-1] / xs[-1])
    hi = math.log(PAPER_GAMMAS[0] / xs[0])
    if hi - lo < math.log(10.0) * (1 - 1e-9):
        return None  # the curve spans less than a decade beyond the window: c is not free
    n = 400
    grid = [lo + (hi - lo) * i / n for i in range(n + 1)]
    values = [misfit(xs, ys, k, m, math.exp(g)) for g in grid]
    best = min((v, i) for i, v in enumerate(values) if v is not None)[1]
    a = grid[max(best - 1, 0)]
    b = grid[min(best + 1, n)]
    golden = (math.sqrt(5) - 1) / 2
    for _ in range(60):
        c1 = b - golden * (b - a)
        c2 = a + golden * (b - a)
        if misfit(xs, ys, k, m, math.exp(c1)) <= misfit(xs, ys, k, m, math.exp(c2)):
            b = c2
        else:
            a = c1
    c = math.exp(0.5 * (a + b))
    return c, misfit(xs, ys, k, m, c)


def calibrate(points, k, m, draws=400, seed=1):
    """The calibration of c from points at load_scale 1 over Gamma: a dict of everything the
    report shows, or None when fewer than two points or the window does not fit."""
    rows = []
    for p in points:
        eta = average(p, "eta_r")
        if eta is None:
            continue
        x = param(p, "contact.shear_rate") / param(p, "contact.load_scale")
        rows.append((x, p, eta))
    rows.sort(key=lambda r: r[0])
    if len(rows) < 2:
        return None
    xs = [r[0] for r in rows]
    ys = [r[2][0] for r in rows]
    found = fit_load_scale(xs, ys, k, m)
    if found is None:
        return {"xs": xs, "rows": rows, "c": None}
    c, cost = found
    # A best c on the edge of the range the curve allows may have its optimum beyond it.
    edge = min(abs(math.log(c) - math.log(PAPER_GAMMAS[-1] / xs[-1])),
               abs(math.log(c) - math.log(PAPER_GAMMAS[0] / xs[0]))) < 1e-3
    rng = random.Random(seed)
    logs = []
    for _ in range(draws):
        drawn = [max(1e-6, r[2][0] + rng.gauss(0.0, r[2][1])) for r in rows]
        again = fit_load_scale(xs, drawn, k, m)
        if again is not None:
            logs.append(math.log10(again[0]))
    mean = sum(logs) / len(logs)
    spread = math.sqrt(sum((v - mean) ** 2 for v in logs) / max(1, len(logs) - 1))
    return {"xs": xs, "rows": rows, "c": c, "cost": cost, "log10_c_sd": spread, "edge": edge,
            "rms_log": math.sqrt(cost / len(PAPER_GAMMAS))}


# ---------------------------------------------------------------------------------------------
# The studies' fits, by `fibershear fit` (GSL's weighted nonlinear least squares)


def find_fibershear(root):
    """The fibershear executable for the fits: $FIBERSHEAR, else the release build, else PATH."""
    candidates = [os.environ.get("FIBERSHEAR"),
                  os.path.join(root, "build", "release", "fibershear"),
                  shutil.which("fibershear")]
    for c in candidates:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    return None


def run_fit(fibershear, model, x_name, rows, beta=None):
    """One fit of eta_r over rows [(x, (mean, stderr, drifting))] by `fibershear fit --json`:
    {name: (value, stderr)} plus chi2, dof, or None with fewer than three rows. The weighted
    errors are scaled by sqrt(chi2 / dof) where that exceeds 1 (the scatter about the law is
    then larger than the error bars: the law does not describe the points exactly)."""
    rows = [r for r in rows if r[1] is not None]
    if len(rows) < 3:
        return None
    if fibershear is None:
        raise SystemExit("report: a fit needs the fibershear executable: build it, or set "
                         "FIBERSHEAR=/path/to/fibershear")
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "fit.csv")
        with open(data, "w") as f:
            f.write("%s,eta_r,eta_r_stderr\n" % x_name)
            for x, (mean, err, _) in rows:
                f.write("%r,%r,%r\n" % (x, mean, max(err, 1e-3 * abs(mean))))
        cmd = [fibershear, "fit", data, "--model", model, "--x", x_name, "--json"]
        if beta is not None:
            cmd += ["--beta", repr(beta)]
        done = subprocess.run(cmd, text=True, capture_output=True)
    if done.returncode != 0:
        return {"error": done.stderr.strip().splitlines()[-1] if done.stderr.strip() else
                "exit %d" % done.returncode}
    fit = json.loads(done.stdout)
    dof = fit["dof"]
    scale = max(1.0, math.sqrt(fit["chi2"] / dof)) if dof > 0 else 1.0
    out = {name: (p["value"], p["stderr"] * scale) for name, p in fit["parameters"].items()}
    out["chi2_dof"] = fit["chi2"] / dof if dof > 0 else None
    out["points"] = len(rows)
    return out


def trend(vals, sign):
    """Whether y follows the sign (+1 rises, -1 falls) along vals [(x, (mean, stderr, _))],
    sorted by x: no step goes against it by more than two standard errors, and the whole
    change goes with it by more than two. None with fewer than two values."""
    vals = [v for v in vals if v[1] is not None]
    if len(vals) < 2:
        return None
    steps_ok = all(sign * (b[1][0] - a[1][0]) >= -2 * math.hypot(a[1][1], b[1][1])
                   for a, b in zip(vals, vals[1:]))
    first, last = vals[0][1], vals[-1][1]
    overall = sign * (last[0] - first[0]) > 2 * math.hypot(first[1], last[1])
    return steps_ok and overall


def with_fit_error(fit, name, digits=3):
    value, err = fit[name]
    return "%s +- %s" % (g(value, digits), g(err, 2))


# ---------------------------------------------------------------------------------------------
# Formatting


def g(value, digits=3):
    if value is None:
        return "-"
    if value == 0:
        return "0"
    text = "%.*g" % (digits, value)
    if "e+" in text and abs(value) < 1e6:
        text = "%d" % round(float(text))
    return text


def with_error(entry, digits=3):
    if entry is None:
        return "-"
    mean, err, drifting = entry
    return "%s +- %s%s" % (g(mean, digits), g(err, 2), " *" if drifting else "")


def markdown_table(head, rows):
    out = ["| " + " | ".join(h.replace("|", "\\|") for h in head) + " |",
           "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return "\n".join(out)


def wall_check(point):
    check = point["summary"].get("wall_stress_check", {})
    try:
        diff = check["eta_r"]["mean"] - check["wall_minus_reynolds"]["mean"]
        err = math.hypot(check["eta_r"]["stderr"], check["wall_minus_reynolds"]["stderr"])
    except (KeyError, TypeError):
        return "-"
    return "ok" if abs(diff) <= 2 * err + 1e-12 else "FAILS (%s +- %s)" % (g(diff), g(err))


def no_slip_residual(point):
    """The mean over the averaging window of the rms no-slip residual that log.txt reports at
    every output ('strain S: ... no-slip residual rms R ...'), or None."""
    log = os.path.join(point["path"], "log.txt")
    start = point["summary"].get("averaging", {}).get("from", 0.0)
    values = []
    if os.path.isfile(log):
        with open(log) as f:
            for line in f:
                m = re.search(r"strain ([0-9.eE+-]+): .*no-slip residual rms ([0-9.eE+-]+)", line)
                if m and float(m.group(1)) >= start:
                    values.append(float(m.group(2)))
    return sum(values) / len(values) if values else None


def gnuplot_figure(name, settings, blocks, plots):
    """(name, gnuplot script) of a PNG figure: the settings, the data blocks, one plot line."""
    return (name, "set terminal pngcairo size 900,600\nset output '%s'\nset grid\n%s%splot %s\n"
            % (name, settings, "".join(blocks), ", ".join(plots)))


def contact_share(point):
    """The contact part's share of the particle stress, eta_contact / (eta_r - 1)."""
    eta, contact = average(point, "eta_r"), average(point, "eta_contact")
    if not eta or not contact or eta[0] <= 1:
        return "-"
    return "%.0f %%" % (100 * contact[0] / (eta[0] - 1))


# core_shear_rate below which the middle half of the gap counts as a plug: it moves as one body
# and the walls shear only the layers beside them, so eta_r is the stress of those layers.
PLUG_BELOW = 0.5
# and below which it shears only in part (a verdict's wording; the tables mark plugs only)
PARTLY_BELOW = 0.75


def profile_slope(path):
    """The least-squares slope du/dy of a profile.csv (y, u at the cell centres) over the
    centres of the middle half of the gap, as the column core_shear_rate is computed."""
    with open(path) as f:
        rows = [(float(r["y"]), float(r["u"])) for r in csv.DictReader(f)]
    if len(rows) < 2:
        return None
    dy = rows[1][0] - rows[0][0]
    ly = len(rows) * dy
    mid = [(y, u) for y, u in rows if 0.25 * ly - 1e-9 * dy <= y <= 0.75 * ly + 1e-9 * dy]
    if len(mid) < 2:
        return None
    my = sum(y for y, _ in mid) / len(mid)
    mu = sum(u for _, u in mid) / len(mid)
    return (sum((y - my) * (u - mu) for y, u in mid) /
            sum((y - my) ** 2 for y, _ in mid))


def core_shear(point):
    """(entry, source): the shear rate of the middle half of the gap in gamma_dot, as
    (mean, stderr, drifting). source "window": the column core_shear_rate averaged over the
    window; "end": a point run before that column, the slope of its final profile.csv (one
    instant, no error bar). (None, None) without either."""
    entry = average(point, "core_shear_rate")
    if entry:
        return entry, "window"
    path = os.path.join(point["path"], "profile.csv")
    if os.path.isfile(path):
        slope = profile_slope(path)
        if slope is not None:
            return (slope, 0.0, False), "end"
    return None, None


def is_plug(point):
    """True or False where the point's core shear rate is known, else None."""
    entry, _ = core_shear(point)
    return None if entry is None else entry[0] < PLUG_BELOW


def flow_word(point):
    """How the middle of the gap moves, in words: "plug" (core shear rate below PLUG_BELOW),
    "shears in part" (below PARTLY_BELOW), "flows"; "unknown" without the core shear rate."""
    entry, _ = core_shear(point)
    if entry is None:
        return "unknown"
    return ("plug" if entry[0] < PLUG_BELOW else
            "shears in part" if entry[0] < PARTLY_BELOW else "flows")


def constraint_ratio(point):
    """Maxwell's count for the contact network, per fiber: a sticking contact holds three
    relative motions (normal and two tangential), a sliding one only the normal one, and a
    contact is shared by two fibers, so z contacts per fiber with a share s sliding give
    z (3 (1 - s) + s) / 2 constraints against the 5 degrees of freedom of a rigid rod
    (translation, and rotation but about its axis): the network is over-constrained, and
    can lock, where the ratio z (3 - 2 s) / 10 passes 1. None without both averages."""
    z, s = average(point, "contacts_per_fiber"), average(point, "sliding_fraction")
    if not z or not s:
        return None
    return z[0] * (3.0 - 2.0 * s[0]) / 10.0


def case_label(point):
    """A prediction point's case in words: AR, phi, Gamma, and what differs from the studies'
    base (eps_r 0.05, B~ 0.07, load-dependent friction, 1 sub-step)."""
    def get(dotted, default):
        return param_or(point, dotted, default)
    text = "AR %s, phi %s, Gamma %s" % (g(get("fibers.aspect_ratio", None)),
                                         g(get("fibers.volume_fraction", None)),
                                         g(get("contact.shear_rate", None)))
    if abs(get("contact.roughness", 0.05) - 0.05) > 1e-12:
        text += ", eps_r %s" % g(param(point, "contact.roughness"))
    if abs(get("fibers.bending_rigidity", 0.07) - 0.07) > 1e-12:
        text += ", B~ %s" % g(param(point, "fibers.bending_rigidity"))
    if get("contact.friction", "load-dependent") != "load-dependent":
        text += ", constant mu %s" % g(get("contact.friction_coefficient", None))
    if abs(get("contact.load_scale", 2380.0) - 2380.0) > 1e-9:
        text += ", c %s" % g(param(point, "contact.load_scale"))
    return text


def core_text(point):
    """The core shear rate for a table: "0.01 +- 0.002 plug", "0.98 (end)", or "-"."""
    entry, source = core_shear(point)
    if entry is None:
        return "-"
    text = with_error(entry, 2) if source == "window" else g(entry[0], 2) + " (end)"
    return text + (" plug" if entry[0] < PLUG_BELOW else "")


def window(point):
    s = point["summary"]
    return "%s (%s-%s)" % (g(s.get("strain")), g(s.get("averaging", {}).get("from")),
                           g(s.get("strain")))


# ---------------------------------------------------------------------------------------------
# The report


class Report:
    def __init__(self, results, reference, figures, fibershear=None):
        self.results = results
        self.figures = figures
        self.fibershear = fibershear
        self.curve = None  # the calibration curve: (Gamma / c values, eta_r values)
        self.curves = {}  # every calibration study's curve, the same way, by its name
        self.fitted_c = None
        self.found = {}  # finding number -> computed text, the reduced gap's (findings)
        self.found_gap8 = {}  # the same, the 8 L gap's (findings_gap8)
        self.state = {}  # a study's report key -> what its method returned (the findings read)
        self.values = {}
        self.tables = {}
        self.plots = []  # (name, gnuplot script)
        self.power_law = {round(float(r["phi"]), 4): (float(r["k"]), float(r["m"]))
                          for r in read_reference(os.path.join(reference, "seed_power_law.csv"))}
        self.jamming_ar = {round(float(r["aspect_ratio"])): (float(r["alpha"]), float(r["phi_m"]))
                           for r in read_reference(
                               os.path.join(reference, "seed_jamming_aspect_ratio.csv"))}
        self.jamming_roughness = {
            round(float(r["roughness"]), 4): (float(r["alpha"]), float(r["phi_m"]))
            for r in read_reference(os.path.join(reference, "seed_jamming_roughness.csv"))}

    def study(self, name):
        return read_points(os.path.join(self.results, name))

    def calibration(self, name="calibration/phi010", key="calibration", primary=True):
        """The calibration curve of study `name` at phi 0.10 and the load scale c that fits
        the paper's power law to it; its values and tables under `key`. The primary curve's
        c and curve are what the predictions use (curve_at, fitted_c)."""
        points = self.study(name)
        k, m = self.power_law[0.1]
        cal = calibrate(points, k, m)
        if cal is not None:
            self.curves[name] = (cal["xs"], [r[2][0] for r in cal["rows"]])
            if primary:
                self.curve = self.curves[name]
        v = self.values
        v[key + ".points"] = str(len(points))
        v[key + ".core_hours"] = g(sum(p["core_hours"] for p in points), 2)
        v["paper.k010"], v["paper.m010"] = g(k), g(m)
        rows = []
        for p in sorted(points, key=lambda p: param(p, "contact.shear_rate")):
            rows.append([g(param(p, "contact.shear_rate") / param(p, "contact.load_scale")),
                         window(p), with_error(average(p, "eta_r")),
                         with_error(average(p, "eta_contact")),
                         with_error(average(p, "mu_avg")),
                         with_error(average(p, "contacts_per_fiber")),
                         with_error(average(p, "N1")), with_error(average(p, "N2")),
                         g(average(p, "max_overlap")[0] if average(p, "max_overlap") else None),
                         core_text(p), wall_check(p), g(p["core_hours"], 2)])
        self.tables[key] = markdown_table(
            ["Gamma / c", "strain (window)", "eta_r", "eta_contact", "mu_avg",
             "contacts per fiber", "N1", "N2", "max overlap / d", "core shear rate",
             "wall check", "core-h"],
            rows) if rows else "(no finished point yet)"
        drifting = [p for p in points if (average(p, "eta_r") or (0, 0, False))[2]]
        v[key + ".drifting"] = (
            "none" if not drifting else ", ".join(
                g(param(p, "contact.shear_rate")) for p in drifting))
        if cal is None or cal["c"] is None:
            for part in ("rms_percent", "thinning_here", "thinning_paper", "curve_range",
                         "c_value"):
                v[key + "." + part] = "-"
            v[key + ".c"] = "not yet determined"
            v[key + ".fit"] = "c is not yet determined."
            v[key + ".verdict"] = (
                "The curve does not yet span the paper's three decades Gamma = 1-1000 with a "
                "decade to spare, so c is not yet free to move (%s finished points)."
                % len(points))
            self.tables[key + "_fit"] = "(not enough points)"
            v[key + ".figure"] = ""
            return
        c = cal["c"]
        xs = cal["xs"]
        ys = [r[2][0] for r in cal["rows"]]
        if primary:
            self.fitted_c = c
        mus = [(average(r[1], "mu_avg") or (0.0, 0, False))[0] for r in cal["rows"]]
        contact = [(average(r[1], "eta_contact") or (0.0, 0, False))[0] for r in cal["rows"]]
        v[key + ".c"] = "%s (log10 c = %s +- %s)" % (g(c), g(math.log10(c)),
                                                          g(cal["log10_c_sd"], 2))
        v[key + ".c_value"] = g(c)
        v[key + ".fit"] = "c = %s, an rms misfit of %s %% in eta_r." % (
            v[key + ".c"], g(100 * (math.exp(cal["rms_log"]) - 1), 2))
        v[key + ".rms_percent"] = g(100 * (math.exp(cal["rms_log"]) - 1), 2)
        fit_rows = []
        ratios = []
        for gamma in PAPER_GAMMAS:
            x = gamma / c
            e = interpolate_loglog(xs, ys, x)
            paper = k * gamma ** -m
            ratios.append(e / paper)
            fit_rows.append([g(gamma), g(x), g(e), g(paper), "%+.0f %%" % (100 * (e / paper - 1)),
                             g(interpolate_loglin(xs, mus, x)),
                             g(interpolate_loglin(xs, contact, x))])
        self.tables[key + "_fit"] = markdown_table(
            ["Gamma", "Gamma / c", "eta_r here", "eta_r paper", "misfit", "mu_avg here",
             "eta_contact here"], fit_rows)
        thinning_here = fit_rows and (interpolate_loglog(xs, ys, 1.0 / c) /
                                      interpolate_loglog(xs, ys, 1000.0 / c))
        v[key + ".thinning_here"] = g(thinning_here)
        v[key + ".thinning_paper"] = g(1000.0 ** m)
        v[key + ".curve_range"] = "%s to %s" % (g(min(ys)), g(max(ys)))
        low, high = ratios[0], ratios[-1]
        if abs(low - 1) < 0.1 and abs(high - 1) < 0.1:
            verdict = "One c fits both ends of the paper's window within 10 %."
        else:
            parts = []
            if low < 0.9:
                parts.append("at Gamma = 1 this code's eta_r is %s %% below the paper's: the "
                             "curve's highest eta_r, %s at Gamma / c = %s, is %s the paper's %s"
                             % (g(100 * (1 - low), 2), g(max(ys)), g(xs[ys.index(max(ys))]),
                                "below" if max(ys) < k else "above", g(k)))
            if high > 1.1:
                floor = k * 1000.0 ** -m
                if min(ys) > floor:
                    parts.append("at Gamma = 1000 it is %s %% above: its lowest eta_r, %s, is "
                                 "above the paper's %s" % (g(100 * (high - 1), 2), g(min(ys)),
                                                          g(floor)))
                else:
                    parts.append("at Gamma = 1000 it is %s %% above: the curve reaches the "
                                 "paper's %s (it falls to %s) but only further along, since "
                                 "it thins more slowly than the paper's power law"
                                 % (g(100 * (high - 1), 2), g(floor), g(min(ys))))
            if low > 1.1:
                parts.append("at Gamma = 1 it is %s %% above the paper's" % g(100 * (low - 1), 2))
            if high < 0.9:
                parts.append("at Gamma = 1000 it is %s %% below the paper's"
                             % g(100 * (1 - high), 2))
            verdict = "No c fits the whole window within 10 %: " + "; ".join(parts) + "."
        if cal["edge"]:
            verdict += (" The best c lies on the edge of the range that the finished points "
                        "allow: points further along the curve may move it.")
        v[key + ".verdict"] = verdict
        figure = "%s.png" % name.replace("/", "_")
        v[key + ".figure"] = "![eta_r against Gamma / c](figures/%s)" % figure
        size = param_or(points[0], "domain.size", None)
        self.plot_calibration(cal, k, m, figure, "in the %s L gap" % g(size[1]) if size else "")

    def plot_calibration(self, cal, k, m, figure, where):
        c = cal["c"]
        data = "\n".join("%r %r %r" % (r[0], r[2][0], r[2][1]) for r in cal["rows"])
        script = (
            "set terminal pngcairo size 800,560\nset output '%s'\n"
            "set logscale x\nset logscale y\nset grid\nset key top right\n"
            "set format x '10^{%%L}'\nset ytics (1, 1.5, 2, 3, 4, 5, 6, 8, 10)\n"
            "set xlabel 'Gamma / c'\nset ylabel 'eta_r'\n"
            "set title 'Calibration at phi 0.10, AR 16 %s: this code (c = 1) and the paper read "
            "at Gamma / c, c = %s'\n"
            "$data << EOD\n%s\nEOD\n"
            "set xrange [%r:%r]\n"
            "plot $data using 1:2:3 with yerrorlines lw 2 title 'this code, eta_r', "
            "(x >= %r && x <= %r) ? %r * (x * %r) ** (-%r) : 1/0 lw 2 dt 2 "
            "title 'paper: %r Gamma^{-%r} at Gamma = c (Gamma / c)'\n"
            % (figure, where, g(c), data, cal["xs"][0] / 2, cal["xs"][-1] * 2,
               1.0 / c, 1000.0 / c, k, c, m, k, m))
        self.plots.append((figure, script))

    # -----------------------------------------------------------------------------------------
    # The studies

    def curve_at(self, x, calibration=None):
        """The calibration curve's eta_r at Gamma / c = x (PCHIP), or None outside it: the
        primary curve's, or that of the calibration study `calibration` (curves)."""
        curve = self.curve if calibration is None else self.curves.get(calibration)
        if curve is None or len(curve[0]) < 2:
            return None
        return interpolate_loglog(curve[0], curve[1], x)

    def fit(self, model, x_name, rows, beta=None):
        return run_fit(self.fibershear, model, x_name, rows, beta)

    def explicit(self):
        """The seed paper's explicit coupling at the calibrated c, beside the implicit curve
        read at the same Gamma / c and the paper's power law at phi 0.10."""
        self.explicit_section("calibration/explicit", "explicit",
                              lambda p: self.curve_at(param(p, "contact.shear_rate") /
                                                      param(p, "contact.load_scale")))

    def explicit_gap8(self):
        """The same in the 8 L gap (calibration/gap8_explicit) at phi 0.05 and 0.10: each point
        beside the implicit coupling's eta_r at the same case, the 8 L calibration curve read
        at Gamma / c at phi 0.10 and the shear-rate study's point at phi 0.05, and the paper's
        power law at its phi."""
        implicit = {}
        for p in self.study("gap8/shear_rate"):
            e = average(p, "eta_r")
            if e:
                implicit[(round(param(p, "fibers.volume_fraction"), 4),
                          param(p, "contact.shear_rate"))] = e[0]

        def implicit_of(p):
            phi = round(param(p, "fibers.volume_fraction"), 4)
            gamma = param(p, "contact.shear_rate")
            if phi == 0.1:
                return self.curve_at(gamma / param(p, "contact.load_scale"), "calibration/gap8")
            return implicit.get((phi, gamma))

        self.explicit_section("calibration/gap8_explicit", "explicit_gap8", implicit_of)

    def explicit_section(self, name, key, implicit_of):
        """The explicit coupling's points of study `name` (values and table under `key`): eta_r
        beside implicit_of(point) (the implicit coupling's at the same case, or None) and the
        paper's power law at the point's phi, with the fall of each from Gamma 1 to 1000 per
        volume fraction, and the points stopped on an instability."""
        points = sorted(self.study(name), key=lambda p: (param(p, "fibers.volume_fraction"),
                                                         param(p, "contact.shear_rate")))
        v = self.values
        v[key + ".points"] = str(len(points))
        v[key + ".core_hours"] = g(sum(p["core_hours"] for p in points), 2)
        rows = []
        by_phi = {}  # {phi: {Gamma: (eta_r explicit or None, eta_r implicit)}}
        for p in points:
            gamma = param(p, "contact.shear_rate")
            phi = round(param(p, "fibers.volume_fraction"), 4)
            k, m = self.power_law.get(phi, (None, None))
            e = average(p, "eta_r")
            implicit = implicit_of(p)
            by_phi.setdefault(phi, {})[gamma] = (e[0] if e else None, implicit)
            rows.append([g(phi), g(gamma), g(param(p, "contact.load_scale")), with_error(e),
                         g(implicit), g(k * gamma ** -m) if k else "-",
                         g(e[0] / implicit) if e and implicit else "-",
                         with_error(average(p, "mu_avg")), with_error(average(p, "eta_contact")),
                         contact_share(p), wall_check(p), g(p["core_hours"], 2)])
        stopped = self.stopped_points(name)
        for p, strain, diagnosis in stopped:
            phi = round(param(p, "fibers.volume_fraction"), 4)
            by_phi.setdefault(phi, {})[param(p, "contact.shear_rate")] = (None, implicit_of(p))
            rows.append([g(phi), g(param(p, "contact.shear_rate")),
                         g(param(p, "contact.load_scale")),
                         "stopped at strain %s: %s" % (g(strain), diagnosis)] + [""] * 8)
        rows.sort(key=lambda r: (float(r[0]), float(r[1])))
        self.tables[key] = markdown_table(
            ["phi", "Gamma", "c", "eta_r explicit", "eta_r implicit", "eta_r paper",
             "explicit / implicit", "mu_avg", "eta_contact", "contact share", "wall check",
             "core-h"], rows) if rows else "(no finished point yet)"
        texts = []
        for phi, by_gamma in sorted(by_phi.items()):
            k, m = self.power_law.get(phi, (None, None))
            lo, hi = by_gamma.get(1.0), by_gamma.get(1000.0)
            if lo and hi and lo[0] and hi[0]:
                texts.append("At phi %s, between Gamma 1 and 1000 the explicit coupling's eta_r "
                             "falls by a factor of %s, against %s with the implicit coupling "
                             "and %s in the paper." % (
                                 g(phi), g(lo[0] / hi[0]),
                                 g(lo[1] / hi[1]) if lo[1] and hi[1] else "-",
                                 g(1000.0 ** m) if m else "-"))
            elif any(e is None for e, _ in by_gamma.values()):
                texts.append("At phi %s the explicit coupling's thinning over the window cannot "
                             "be measured: it does not reach a steady state at both ends."
                             % g(phi))
            else:
                texts.append("At phi %s the comparison needs both ends of the window, Gamma 1 "
                             "and 1000." % g(phi))
        ratios = [e / i for by_gamma in by_phi.values() for e, i in by_gamma.values() if e and i]
        if ratios:
            span = (g(min(ratios)) if g(min(ratios)) == g(max(ratios))
                    else "%s-%s" % (g(min(ratios)), g(max(ratios))))
            texts.append("Its eta_r is %s times the implicit one's at the same case." % span)
        if stopped:
            texts.append(" ".join(
                "At phi %s, Gamma %s the explicit coupling stopped on an instability at strain "
                "%s." % (g(param(p, "fibers.volume_fraction")), g(param(p, "contact.shear_rate")),
                         g(strain)) for p, strain, _ in stopped))
            texts.append("The implicit coupling ran every point of the calibration curve, on "
                         "both sides of these Gamma / c, to the end.")
        v[key + ".verdict"] = " ".join(texts) if texts else (
            "No finished point yet (%d)." % len(points))

    def time_step(self):
        """The dt study from a steady state (timestep/dt_warm): every quantity at each dt beside
        the next smaller dt's, and the largest dt whose rheology and microstructure (eta_r, its
        contact part, N1, N2, contacts per fiber, mu_avg) agree with dt / 2 within two combined
        standard errors. The largest overlap and the no-slip residual are shown beside them:
        a maximum and a per-step error, they change with dt by construction, and the verdict
        gives by how much."""
        points = sorted(self.study("timestep/dt_warm"), key=lambda p: param(p, "time.dt"))
        v = self.values
        v["time_step.points"] = str(len(points))
        v["time_step.core_hours"] = g(sum(p["core_hours"] for p in points), 2)
        compared = ["eta_r", "eta_contact", "N1", "N2", "contacts_per_fiber", "mu_avg"]
        rows, agree, change = [], {}, {}
        for i, p in enumerate(points):
            dt = param(p, "time.dt")
            slip = no_slip_residual(p)
            worst = None
            if i > 0 and abs(param(points[i - 1], "time.dt") - dt / 2) < 1e-12 * dt:
                half = points[i - 1]
                worst = largest_distance(p, half, compared)
                agree[dt] = worst is not None and worst[0] <= 2.0
                overlap, overlap_half = average(p, "max_overlap"), average(half, "max_overlap")
                change[dt] = (overlap[0] / overlap_half[0] - 1 if overlap and overlap_half
                              else None, slip / no_slip_residual(half)
                              if slip and no_slip_residual(half) else None)
            rows.append([g(dt)] + [with_error(average(p, n)) for n in compared] +
                        [with_error(average(p, "max_overlap")), g(slip),
                         "-" if worst is None else "%s (%s)" % (g(worst[0], 2), worst[1]),
                         g(p["core_hours"], 2)])
        self.time_step_stopped = self.stopped_points("timestep/dt_warm")
        for p, strain, diagnosis in self.time_step_stopped:
            rows.append([g(param(p, "time.dt")), "stopped at strain %s: %s" % (g(strain),
                                                                              diagnosis)] +
                        [""] * (len(compared) + 4))
        self.tables["time_step"] = markdown_table(
            ["dt", "eta_r", "eta_contact", "N1", "N2", "contacts per fiber", "mu_avg",
             "max overlap / d", "no-slip residual rms", "largest |difference| from dt/2 in "
             "standard errors", "core-h"], rows) if rows else "(no finished point yet)"
        if not agree:
            v["time_step.verdict"] = "Not yet determined (%d finished points)." % len(points)
            return
        passing = [dt for dt in sorted(agree) if all(agree[d] for d in sorted(agree) if d <= dt)]
        if passing:
            dt = passing[-1]
            overlap, slip = change[dt]
            text = ("The largest dt whose eta_r, contact part, N1, N2, contacts and mu_avg all "
                    "agree with dt / 2 within two standard errors is %s." % g(dt))
            if overlap is not None and slip is not None:
                text += (" There the largest overlap is %s %% %s than at dt / 2 and the rms "
                         "no-slip residual %s times as large." % (
                             g(abs(100 * overlap), 2), "larger" if overlap > 0 else "smaller",
                             g(slip, 2)))
            stopped = sorted(g(param(p, "time.dt")) for p, _, _ in self.time_step_stopped)
            if stopped:
                text += " dt = %s stopped on an instability (the table gives where)." % (
                    ", ".join(stopped))
            v["time_step.verdict"] = text
        else:
            first_bad = min(d for d, ok in agree.items() if not ok)
            v["time_step.verdict"] = (
                "dt = %s already differs from dt / 2 by more than two standard errors; "
                "the smallest dt here (%s) is the only one validated." % (
                    g(first_bad), g(param(points[0], "time.dt"))))

    def stiffness(self):
        """The softer contact (timestep/stiffness_warm): each (K, dt) beside the validated
        K = 100, dt = 1e-4 point of timestep/dt_warm, from the same warm start; the largest
        distance over the quantities the dt study compares, in combined standard errors, and
        the overlap against the roughness height."""
        v = self.values
        points = sorted(self.study("timestep/stiffness_warm"),
                        key=lambda p: (param(p, "contact.stiffness"), param(p, "time.dt")))
        reference = [p for p in self.study("timestep/dt_warm")
                     if abs(param(p, "time.dt") - 1e-4) < 1e-12]
        v["stiffness.points"] = str(len(points))
        v["stiffness.core_hours"] = g(sum(p["core_hours"] for p in points), 2)
        compared = ["eta_r", "eta_contact", "N1", "N2", "contacts_per_fiber", "mu_avg"]
        rows, verdicts = [], []
        ref = reference[0] if reference and points else None
        for p in ([ref] if ref else []) + points:
            worst = None
            if p is not ref and ref is not None:
                worst = largest_distance(p, ref, compared)
            overlap = average(p, "max_overlap")
            rows.append([g(param(p, "contact.stiffness")), g(param(p, "time.dt"))] +
                        [with_error(average(p, n)) for n in compared] +
                        [with_error(overlap),
                         g(overlap[0] / param(p, "contact.roughness"), 2) if overlap else "-",
                         g(no_slip_residual(p)),
                         "reference" if p is ref else
                         "-" if worst is None else "%s (%s)" % (g(worst[0], 2), worst[1]),
                         g(p["core_hours"], 2)])
            if worst is not None:
                e, e_ref = average(p, "eta_r"), average(ref, "eta_r")
                c, c_ref = average(p, "eta_contact"), average(ref, "eta_contact")
                verdicts.append(
                    "K = %s at dt = %s %s K = 100 at dt = 1e-4 (largest distance %s "
                    "standard errors, in %s; eta_r %s %%, contact part %s %%), with a "
                    "largest overlap %s times the roughness height." % (
                        g(param(p, "contact.stiffness")), g(param(p, "time.dt")),
                        "agrees within two standard errors with" if worst[0] <= 2.0
                        else "differs by more than two standard errors from",
                        g(worst[0], 2), worst[1],
                        "%+.1f" % (100 * (e[0] / e_ref[0] - 1)) if e and e_ref else "-",
                        "%+.1f" % (100 * (c[0] / c_ref[0] - 1)) if c and c_ref else "-",
                        g(overlap[0] / param(p, "contact.roughness"), 2) if overlap else "-"))
        self.tables["stiffness"] = markdown_table(
            ["K", "dt", "eta_r", "eta_contact", "N1", "N2", "contacts per fiber", "mu_avg",
             "max overlap / d", "/ eps_r", "no-slip residual rms",
             "largest |difference| from K 100, dt 1e-4 in standard errors", "core-h"],
            rows) if points else "(no finished point yet)"
        v["stiffness.verdict"] = " ".join(verdicts) if verdicts else (
            "Not yet determined (%d finished points)." % len(points))

    def substeps(self):
        """Fiber sub-steps (timestep/substeps_warm at phi 0.10, timestep/substeps_warm_phi015 at
        phi 0.15): each (dt, m) beside its study's own (1e-4, 1) point from the same warm start,
        the largest distance over the quantities the dt study compares in combined standard
        errors, and the core-seconds per strain unit of each run (its log's time in all over
        its strain; the runs shared the machine with others, so the cost ratios are a guide;
        docs/performance.md gives a quiet A/B)."""
        v = self.values
        compared = ["eta_r", "eta_contact", "N1", "N2", "contacts_per_fiber", "mu_avg"]
        verdicts, counted, hours = [], 0, 0.0
        for name, phi, key in (("timestep/substeps_warm", "0.10", "substeps"),
                               ("timestep/substeps_warm_phi015", "0.15", "substeps_phi015"),
                               ("timestep/substeps_gap8", "0.10 in the 8 L gap",
                                "substeps_gap8"),
                               ("timestep/substeps_gap8_phi015", "0.15 in the 8 L gap",
                                "substeps_gap8_phi015"),
                               ("timestep/substeps_gap8_phi015_flowing",
                                "0.15 in the 8 L gap, flowing (Gamma 1000)",
                                "substeps_gap8_phi015_flowing")):
            points = sorted(self.study(name), key=lambda p: param(p, "time.dt"))
            counted += len(points)
            hours += sum(p["core_hours"] for p in points)
            # The reference: dt 1e-4 in the fewest sub-steps the study runs it (1, or 2 in
            # the 8 L gap, where the studies run it so).
            refs = sorted((p for p in points if abs(param(p, "time.dt") - 1e-4) < 1e-12),
                          key=lambda p: param(p, "coupling.substeps"))
            ref = refs[0] if refs else None
            # The yardstick: how far dt = 5e-5 lies from dt = 1e-4 from the same warm start
            # (this study's point, or at phi 0.10 the dt study's), quantity by quantity.
            halves = [p for p in points + (self.study("timestep/dt_warm") if phi == "0.10"
                                           else [])
                      if param(p, "coupling.substeps") == 1
                      and abs(param(p, "time.dt") - 5e-5) < 1e-12]
            spread = {}
            if ref is not None and halves:
                for n in compared:
                    a, b = average(halves[0], n), average(ref, n)
                    if a and b:
                        spread[n] = abs(a[0] - b[0])
            rows = []
            for p in points:
                m = param(p, "coupling.substeps")
                strain = param(p, "time.strain")
                per_strain = 3600.0 * p["core_hours"] / strain if strain else None
                worst = None if p is ref or ref is None else largest_distance(p, ref, compared)
                beyond = None  # the largest |difference| over max(2 sigma, the 5e-5 spread)
                if worst is not None and spread and p not in halves:
                    ratios = []
                    for n in compared:
                        x, y = average(p, n), average(ref, n)
                        if x and y and n in spread:
                            allowed = max(2.0 * math.hypot(x[1], y[1]), spread[n])
                            ratios.append((abs(x[0] - y[0]) / allowed if allowed > 0
                                           else math.inf, n))
                    beyond = max(ratios) if ratios else None
                ref_cost = 3600.0 * ref["core_hours"] / param(ref, "time.strain") if ref else None
                rows.append([g(param(p, "time.dt")), str(m)] +
                            [with_error(average(p, n)) for n in compared] +
                            [with_error(average(p, "max_overlap")), g(no_slip_residual(p)),
                             "reference" if p is ref else
                             "-" if worst is None else "%s (%s)" % (g(worst[0], 2), worst[1]),
                             "yardstick" if p in halves else
                             "-" if beyond is None else "%s (%s)" % (g(beyond[0], 2), beyond[1]),
                             g(per_strain, 3) if per_strain else "-",
                             g(ref_cost / per_strain, 2) if ref_cost and per_strain else "-"])
                if worst is not None and p in halves:
                    verdicts.append(
                        "At phi %s, dt = 5e-5 lies %s standard errors (in %s) from dt = 1e-4: "
                        "the yardstick of the last column but two." % (
                            phi, g(worst[0], 2), worst[1]))
                elif worst is not None:
                    e, e_ref = average(p, "eta_r"), average(ref, "eta_r")
                    c, c_ref = average(p, "eta_contact"), average(ref, "eta_contact")
                    if beyond is None:
                        agreement = ("agrees within two standard errors with" if worst[0] <= 2.0
                                     else "differs by more than two standard errors from")
                    elif beyond[0] <= 1.0:
                        agreement = ("agrees, within two standard errors or the distance of "
                                     "dt = 5e-5 from 1e-4 (%s of it at most, in %s), with" % (
                                         g(beyond[0], 2), beyond[1]))
                    else:
                        agreement = ("differs, by %s times the larger of two standard errors "
                                     "and the distance of dt = 5e-5 from 1e-4 in %s, from" % (
                                         g(beyond[0], 2), beyond[1]))
                    verdicts.append(
                        "At phi %s, dt = %s in %d sub-step(s) %s dt = 1e-4%s (largest distance "
                        "%s standard errors, in %s; eta_r %s %%, contact part %s %%)." % (
                            phi, g(param(p, "time.dt")), m, agreement,
                            "" if param(ref, "coupling.substeps") == 1 else
                            " in %d sub-steps" % param(ref, "coupling.substeps"),
                            g(worst[0], 2), worst[1],
                            "%+.1f" % (100 * (e[0] / e_ref[0] - 1)) if e and e_ref else "-",
                            "%+.1f" % (100 * (c[0] / c_ref[0] - 1)) if c and c_ref else "-"))
            for p, strain, diagnosis in self.stopped_points(name):
                rows.append([g(param(p, "time.dt")), str(param(p, "coupling.substeps")),
                             "stopped at strain %s: %s" % (g(strain), diagnosis)] +
                            [""] * (len(compared) + 5))
                verdicts.append("At phi %s, dt = %s in %d sub-steps stopped on an instability "
                                "at strain %s." % (phi, g(param(p, "time.dt")),
                                                   param(p, "coupling.substeps"), g(strain)))
            self.tables[key] = markdown_table(
                ["dt", "sub-steps", "eta_r", "eta_contact", "N1", "N2", "contacts per fiber",
                 "mu_avg", "max overlap / d", "no-slip residual rms",
                 "largest |difference| from dt 1e-4 in standard errors",
                 "largest |difference| / max(2 sigma, distance of 5e-5 from 1e-4)",
                 "core-s per strain", "speed-up"], rows) if rows else "(no finished point yet)"
        v["substeps.points"] = str(counted)
        v["substeps.core_hours"] = g(hours, 2)
        v["substeps.verdict"] = " ".join(verdicts) if verdicts else (
            "Not yet determined (%d finished points)." % counted)

    def stopped_points(self, name):
        """The points of a stored sweep that stopped on an instability: [(point, strain,
        diagnosis)], the diagnosis being log.txt's 'stopped by an instability: ...' line."""
        out = []
        for point in read_points(os.path.join(self.results, name), status="instability"):
            diagnosis = "-"
            log = os.path.join(point["path"], "log.txt")
            if os.path.isfile(log):
                with open(log) as f:
                    for line in f:
                        m = re.search(r"stopped by an instability: (.*)$", line.rstrip())
                        if m:
                            diagnosis = m.group(1)
            out.append((point, point["summary"].get("strain"), diagnosis))
        return out

    def seeds(self):
        """Each point of a second-seed sweep (calibration/seed2, prediction/seeds, and in the 8 L
        gap calibration/gap8_seed2, gap8/seeds) beside the committed point of the same case
        with another seed: eta_r and mu_avg of both, and their difference in combined standard
        errors."""
        def case_key(point):
            params = json.loads(json.dumps(point["summary"]["parameters"]))
            params.get("fibers", {}).pop("seed", None)
            for section in ("output", "limits", "start"):
                params.pop(section, None)
            return json.dumps(params, sort_keys=True)

        others = {}
        for root, _, files in sorted(os.walk(self.results)):
            if "sweep.toml" in files and not root.endswith(("seed2", "seeds")):
                for p in read_points(root):
                    if not is_reused(p["path"]):  # its original is stored too
                        others.setdefault(case_key(p), []).append(p)
        rows = []
        for name in ("calibration/seed2", "prediction/seeds", "calibration/gap8_seed2",
                     "gap8/seeds"):
            for p in self.study(name):
                for q in others.get(case_key(p), []):
                    if param(q, "fibers.seed") == param(p, "fibers.seed"):
                        continue
                    a, b = average(q, "eta_r"), average(p, "eta_r")
                    err = math.hypot(a[1], b[1]) if a and b else 0
                    rows.append([name + "/" + p["dir"], str(param(q, "fibers.seed")),
                                 str(param(p, "fibers.seed")), with_error(a), with_error(b),
                                 g(abs(a[0] - b[0]) / err, 2) if a and b and err > 0 else "-",
                                 with_error(average(q, "mu_avg")),
                                 with_error(average(p, "mu_avg"))])
        self.tables["seeds"] = markdown_table(
            ["point", "seed", "other seed", "eta_r", "eta_r, other seed",
             "|difference| in standard errors", "mu_avg", "mu_avg, other seed"], rows) \
            if rows else "(no second-seed point yet)"

    # The shear-rate studies: {report key: (studies, the calibration curve of their gap)}. The
    # reduced gap's studies and the 8 L gap's are kept apart: their eta_r differ (a plug in the
    # reduced gap, docs/reproduction.md), and each gap has its own calibrated c.
    SHEAR_RATE_STUDIES = {
        "shear_rate": (("prediction/shear_rate", "prediction/shear_rate_default"),
                       "calibration/phi010"),
        "shear_rate_gap8": (("gap8/shear_rate", "gap8/shear_rate_default"), "calibration/gap8"),
    }

    def shear_rate_groups(self, key="shear_rate"):
        """{(c, phi): [(Gamma, point, source)]}: the shear-rate study `key` (SHEAR_RATE_STUDIES)
        at each load scale, and at phi 0.10 its calibration curve's points whose Gamma = c
        (Gamma / c) lies in the paper's window."""
        studies, calibration = self.SHEAR_RATE_STUDIES[key]
        groups = {}
        for study in studies:
            for p in self.study(study):
                group = (param(p, "contact.load_scale"), round(param(p, "fibers.volume_fraction"), 4))
                groups.setdefault(group, []).append((param(p, "contact.shear_rate"), p, study))
        for c in sorted({group[0] for group in groups}):
            for p in self.study(calibration):
                gamma = c * param(p, "contact.shear_rate") / param(p, "contact.load_scale")
                if PAPER_GAMMAS[0] * (1 - 1e-9) <= gamma <= PAPER_GAMMAS[-1] * (1 + 1e-9):
                    groups.setdefault((c, 0.1), []).append((gamma, p, calibration))
        for rows in groups.values():
            rows.sort(key=lambda r: r[0])
        return groups

    def shear_rate(self, key="shear_rate"):
        """The shear-rate study `key`: its table, power-law fits and figure under `key`.
        Returns (its groups, as shear_rate_groups, and their fits {(c, phi): fit}): what the
        findings of its gap read (state)."""
        groups = self.shear_rate_groups(key)
        calibration = self.SHEAR_RATE_STUDIES[key][1]
        v = self.values
        own = [p for rows in groups.values() for _, p, src in rows if src != calibration]
        v[key + ".points"] = str(len(own))
        v[key + ".core_hours"] = g(sum(p["core_hours"] for p in own), 2)
        rows, fit_rows = [], []
        fits = {}
        for (c, phi) in sorted(groups, key=lambda group: (-group[0], group[1])):
            for gamma, p, src in groups[(c, phi)]:
                rows.append([g(c), g(phi), g(gamma), with_error(average(p, "eta_r")),
                             contact_share(p), with_error(average(p, "mu_avg")),
                             with_error(average(p, "contacts_per_fiber")),
                             with_error(average(p, "N1")), with_error(average(p, "N2")),
                             with_error(average(p, "end_to_end"), 4), core_text(p),
                             wall_check(p), src.split("/")[-1]])
            fit = self.fit("power-law", "contact.shear_rate",
                           [(gamma, average(p, "eta_r")) for gamma, p, _ in groups[(c, phi)]])
            paper = self.power_law.get(phi, (None, None))
            if fit is None:
                fit_rows.append([g(c), g(phi), str(len(groups[(c, phi)])), "-", "-", "-",
                                 g(paper[0]), g(paper[1])])
            elif "error" in fit:
                fit_rows.append([g(c), g(phi), str(len(groups[(c, phi)])),
                                 "fit failed: " + fit["error"], "", "", g(paper[0]), g(paper[1])])
            else:
                fits[(c, phi)] = fit
                fit_rows.append([g(c), g(phi), str(fit["points"]), with_fit_error(fit, "k"),
                                 with_fit_error(fit, "m"), g(fit["chi2_dof"], 2), g(paper[0]),
                                 g(paper[1])])
        self.tables[key] = markdown_table(
            ["c", "phi", "Gamma", "eta_r", "contact share", "mu_avg", "contacts per fiber", "N1",
             "N2", "end-to-end / L", "core shear rate", "wall check", "from"], rows) if rows else \
            "(no finished point yet)"
        self.tables[key + "_fits"] = markdown_table(
            ["c", "phi", "points", "k", "m", "chi2 / dof", "paper k", "paper m"], fit_rows) \
            if fit_rows else "(no fit yet)"
        v[key + ".figure"] = ""
        if rows:
            self.plot_shear_rate(groups, key)
            v[key + ".figure"] = "![eta_r against Gamma](figures/%s.png)" % key
        return groups, fits

    def plot_shear_rate(self, groups, key):
        blocks, plots = [], []
        for i, (c, phi) in enumerate(sorted(groups, key=lambda group: (-group[0], group[1]))):
            data = "\n".join("%r %r %r" % (gamma, average(p, "eta_r")[0], average(p, "eta_r")[1])
                             for gamma, p, _ in groups[(c, phi)] if average(p, "eta_r"))
            blocks.append("$d%d << EOD\n%s\nEOD\n" % (i, data))
            plots.append("$d%d using 1:2:3 with yerrorlines lw 2 %s title 'phi %s, c = %s'"
                         % (i, "dt 1" if c > 1 else "dt 3", g(phi), g(c)))
        for phi, (k, m) in sorted(self.power_law.items()):
            plots.append("(x >= 1 && x <= 1000) ? %r * x ** (-%r) : 1/0 lw 1 dt 2 lc 'gray' "
                         "title 'paper phi %s: %s Gamma^{-%s}'" % (k, m, g(phi), g(k), g(m)))
        where = "the reduced gap" if key == "shear_rate" else "the 8 L gap"
        self.plots.append(gnuplot_figure(
            key + ".png", "set logscale xy\nset key outside right\nset xrange [0.5:2000]\n"
            "set xlabel 'Gamma'\nset ylabel 'eta_r'\n"
            "set title 'Shear rate in %s: this code at each load scale c, and the paper'\n"
            % where, blocks, plots))

    def jamming_fits(self, groups, x_name):
        """Maron-Pierce fits (beta = 1, and beta free where four or more points allow) of
        {key: [(phi, point)]}: {key: (fit, free fit)}."""
        fits = {}
        for key, rows in groups.items():
            data = [(phi, average(p, "eta_r")) for phi, p in rows]
            fixed = self.fit("maron-pierce", x_name, data, beta=1.0)
            free = self.fit("maron-pierce", x_name, data) if len(data) >= 4 else None
            fits[key] = (fixed, free)
        return fits

    def jamming_row(self, key, rows, fits, paper):
        fixed, free = fits[key]
        if fixed is None or "error" in fixed:
            cells = ["-" if fixed is None else "fit failed: " + fixed["error"], "-", "-"]
        else:
            cells = [with_fit_error(fixed, "alpha"), with_fit_error(fixed, "phi_m"),
                     g(fixed["chi2_dof"], 2)]
        if free is None or "error" in free:
            cells.append("-")
        else:
            cells.append(with_fit_error(free, "beta"))
        plugs = [is_plug(p) for _, p in rows]
        if plugs.count(None) == len(plugs):
            plug_cell = "unknown"
        else:
            plug_cell = "%d of %d%s" % (sum(1 for x in plugs if x), len(rows),
                                        "" if None not in plugs else
                                        ", %d unknown" % plugs.count(None))
        return [g(key), str(len(rows)), "%s-%s" % (g(rows[0][0]), g(rows[-1][0]))] + cells + \
            [plug_cell, g(paper[0]) if paper else "-", g(paper[1]) if paper else "-"]

    # The volume-fraction study in each gap, as SHEAR_RATE_STUDIES: {report key: ((study, its
    # sub-steps), ...)}, a case that a later study of the key finished shown from it. The
    # reduced gap's studies each run one sub-step count (volume_fraction_substeps: the dense
    # short fibers in 2); the 8 L gap's points carry their own dt and sub-steps (None: read
    # from each point, the table showing its dt too).
    VOLUME_FRACTION_STUDIES = {
        "volume_fraction": (("prediction/volume_fraction", 1),
                            ("prediction/volume_fraction_substeps", 2)),
        "volume_fraction_gap8": (("gap8/volume_fraction", None),),
    }
    # The roughness and bending-rigidity studies in each gap: {report key: study}; the
    # constant-friction study's: {report key: (study, the calibration curve of its gap, whose
    # eta_r is the load-dependent law's)}.
    ROUGHNESS_STUDIES = {"roughness": "prediction/roughness", "roughness_gap8": "gap8/roughness"}
    RIGIDITY_STUDIES = {"rigidity": "prediction/bending_rigidity",
                        "rigidity_gap8": "gap8/bending_rigidity"}
    FRICTION_STUDIES = {"friction": ("prediction/friction", "calibration/phi010"),
                        "friction_gap8": ("gap8/friction", "calibration/gap8")}

    def volume_fraction(self, key="volume_fraction"):
        """The volume-fraction study `key` (VOLUME_FRACTION_STUDIES): its table, Maron-Pierce
        fits per aspect ratio and figure under `key`, and the points that stopped on an
        instability with their diagnosis. In the reduced gap, prediction/volume_fraction and
        prediction/volume_fraction_substeps: the AR 12 and 10 points run with 2 fiber
        sub-steps per flow step (a point of both at the same AR and phi: the sub-stepped one,
        since the other's contact step is not converged there). Returns (groups {AR: [(phi,
        point)]}, their fits): what the findings of its gap read (state)."""
        studies = [(self.study(name), m) for name, m in self.VOLUME_FRACTION_STUDIES[key]]
        own_steps = any(m is None for _, m in studies)
        v = self.values
        v[key + ".points"] = str(len(studies[0][0]))
        if len(studies) > 1:
            v[key + ".substep_points"] = str(sum(len(points) for points, _ in studies[1:]))
        v[key + ".core_hours"] = g(sum(p["core_hours"] for points, _ in studies
                                       for p in points), 2)

        def substeps_of(p, m):
            return param(p, "coupling.substeps") if m is None else m

        def case(p):
            return (round(param(p, "fibers.aspect_ratio")),
                    round(param(p, "fibers.volume_fraction"), 6))
        by_case = {case(p): (p, m) for points, m in studies for p in points}
        groups = {}
        substeps = {}
        for (ar, phi), (p, m) in by_case.items():
            groups.setdefault(ar, []).append((param(p, "fibers.volume_fraction"), p))
            substeps[p["path"]] = substeps_of(p, m)
        rows = []
        for ar in sorted(groups):
            groups[ar].sort(key=lambda r: r[0])
            for phi, p in groups[ar]:
                rows.append([g(ar), g(phi)] + ([g(param(p, "time.dt"))] if own_steps else []) +
                            [str(substeps[p["path"]]),
                             with_error(average(p, "eta_r")), contact_share(p),
                             with_error(average(p, "mu_avg")),
                             with_error(average(p, "contacts_per_fiber")),
                             with_error(average(p, "orbit_constant")),
                             with_error(average(p, "N1")), with_error(average(p, "N2")),
                             core_text(p), wall_check(p), g(p["core_hours"], 2)])
        self.tables[key] = markdown_table(
            ["AR", "phi"] + (["dt"] if own_steps else []) +
            ["sub-steps", "eta_r", "contact share", "mu_avg", "contacts per fiber",
             "orbit constant", "N1", "N2", "core shear rate", "wall check", "core-h"], rows) \
            if rows else "(no finished point yet)"
        stopped = []
        for name, m in self.VOLUME_FRACTION_STUDIES[key]:
            for p, strain, diagnosis in self.stopped_points(name):
                steps = substeps_of(p, m)
                stopped.append("AR %s, phi %s, %d sub-step%s: stopped at strain %s (%s)." % (
                    g(param(p, "fibers.aspect_ratio")), g(param(p, "fibers.volume_fraction")),
                    steps, "" if steps == 1 else "s", g(strain), diagnosis))
        v[key + ".stopped"] = (
            "Stopped on an instability, with the diagnosis of its log: " + " ".join(stopped)
            if stopped else "No point stopped on an instability.")
        fits = self.jamming_fits(groups, "fibers.volume_fraction")
        fit_rows = [self.jamming_row(ar, groups[ar], fits, self.jamming_ar.get(ar))
                    for ar in sorted(groups)]
        self.tables[key + "_fits"] = markdown_table(
            ["AR", "points", "phi", "alpha (beta = 1)", "phi_m (beta = 1)", "chi2 / dof",
             "beta (free)", "plugs", "paper alpha", "paper phi_m"], fit_rows) if fit_rows else \
            "(no fit yet)"
        v[key + ".figure"] = ""
        if rows:
            self.plot_volume_fraction(groups, fits, key)
            v[key + ".figure"] = ("![eta_r against phi per aspect ratio]"
                                  "(figures/%s.png)" % key)
        return groups, fits

    def plot_volume_fraction(self, groups, fits, key):
        blocks, plots = [], []
        for i, ar in enumerate(sorted(groups)):
            fixed = fits[ar][0]
            phi_m = fixed["phi_m"][0] if fixed and "error" not in fixed else None
            data = "\n".join("%r %r %r %r" % (phi, phi / phi_m if phi_m else phi,
                                               average(p, "eta_r")[0], average(p, "eta_r")[1])
                             for phi, p in groups[ar] if average(p, "eta_r"))
            blocks.append("$d%d << EOD\n%s\nEOD\n" % (i, data))
            plots.append("$d%d using 1:3:4 with yerrorlines lw 2 title 'AR %s'" % (i, ar))
        where = "" if key == "volume_fraction" else " in the 8 L gap"
        self.plots.append(gnuplot_figure(
            key + ".png", "set logscale y\nset key top left\n"
            "set xlabel 'phi'\nset ylabel 'eta_r'\n"
            "set title 'Volume fraction at Gamma 10%s: eta_r per aspect ratio'\n" % where,
            blocks, plots))

    def roughness(self, key="roughness"):
        """The roughness study `key` (ROUGHNESS_STUDIES): its table and its Maron-Pierce fits
        per roughness at Gamma 10 under `key`. Returns (points, fits): what the findings of its
        gap read (state)."""
        points = self.study(self.ROUGHNESS_STUDIES[key])
        v = self.values
        v[key + ".points"] = str(len(points))
        v[key + ".core_hours"] = g(sum(p["core_hours"] for p in points), 2)
        rows = []
        case = lambda p: (param(p, "contact.roughness"), param(p, "contact.shear_rate"),
                          param(p, "fibers.volume_fraction"))
        for p in sorted(points, key=case):
            eps, gamma, phi = case(p)
            rows.append([g(eps), g(phi), g(gamma), with_error(average(p, "eta_r")),
                         contact_share(p), with_error(average(p, "mu_avg")),
                         with_error(average(p, "contacts_per_fiber")),
                         with_error(average(p, "N1")), with_error(average(p, "N2")),
                         g(average(p, "max_overlap")[0] if average(p, "max_overlap") else None),
                         core_text(p), wall_check(p), g(p["core_hours"], 2)])
        self.tables[key] = markdown_table(
            ["eps_r", "phi", "Gamma", "eta_r", "contact share", "mu_avg", "contacts per fiber",
             "N1", "N2", "max overlap / d", "core shear rate", "wall check", "core-h"], rows) \
            if rows else \
            "(no finished point yet)"
        groups = {}
        for p in points:
            if abs(param(p, "contact.shear_rate") - 10.0) < 1e-9:
                groups.setdefault(round(param(p, "contact.roughness"), 4), []).append(
                    (param(p, "fibers.volume_fraction"), p))
        for rows_ in groups.values():
            rows_.sort(key=lambda r: r[0])
        fits = self.jamming_fits(groups, "fibers.volume_fraction")
        fit_rows = [self.jamming_row(eps, groups[eps], fits, self.jamming_roughness.get(eps))
                    for eps in sorted(groups)]
        self.tables[key + "_fits"] = markdown_table(
            ["eps_r", "points", "phi", "alpha (beta = 1)", "phi_m (beta = 1)", "chi2 / dof",
             "beta (free)", "plugs", "paper alpha", "paper phi_m"], fit_rows) if fit_rows else \
            "(no fit yet)"
        return points, fits

    def rigidity(self, key="rigidity"):
        """The bending-rigidity study `key` (RIGIDITY_STUDIES): its table under `key`. Returns
        its points: what the findings of its gap read (state)."""
        points = self.study(self.RIGIDITY_STUDIES[key])
        v = self.values
        v[key + ".points"] = str(len(points))
        v[key + ".core_hours"] = g(sum(p["core_hours"] for p in points), 2)
        case = lambda p: (param(p, "contact.shear_rate"), param(p, "fibers.bending_rigidity"))
        rows = []
        for p in sorted(points, key=case):
            gamma, b = case(p)
            rows.append([g(gamma), g(b), with_error(average(p, "eta_r")), contact_share(p),
                         with_error(average(p, "N1")), with_error(average(p, "N2")),
                         with_error(average(p, "end_to_end"), 4),
                         with_error(average(p, "orbit_constant")), core_text(p),
                         wall_check(p), g(p["core_hours"], 2)])
        self.tables[key] = markdown_table(
            ["Gamma", "B~", "eta_r", "contact share", "N1", "N2", "end-to-end / L",
             "orbit constant", "core shear rate", "wall check", "core-h"], rows) if rows else \
            "(no finished point yet)"
        return points

    def friction(self, key="friction"):
        """The constant-friction study `key` (FRICTION_STUDIES): its table under `key`, each
        point beside the load-dependent law's eta_r, its gap's calibration curve read at the
        same Gamma / c. Returns its points, sorted by Gamma: what the findings of its gap read
        (state)."""
        study, calibration = self.FRICTION_STUDIES[key]
        points = sorted(self.study(study), key=lambda p: param(p, "contact.shear_rate"))
        v = self.values
        v[key + ".points"] = str(len(points))
        v[key + ".core_hours"] = g(sum(p["core_hours"] for p in points), 2)
        rows = []
        for p in points:
            gamma = param(p, "contact.shear_rate")
            c = param(p, "contact.load_scale")
            rows.append([g(gamma), g(param(p, "contact.friction_coefficient")),
                         with_error(average(p, "eta_r")), with_error(average(p, "eta_contact")),
                         with_error(average(p, "mu_avg")),
                         g(self.curve_at(gamma / c, calibration)),
                         wall_check(p), g(p["core_hours"], 2)])
        self.tables[key] = markdown_table(
            ["Gamma", "mu", "eta_r", "eta_contact", "mu_avg", "eta_r load-dependent",
             "wall check", "core-h"], rows) if rows else "(no finished point yet)"
        return points

    def mechanism(self):
        """Why phi 0.15 does not thin in the reduced gap: how much of the friction the contacts
        carry at every finished calibration and shear-rate point (mechanism/sliding: each
        point continued one strain unit for the columns mu_load and sliding_fraction), and the
        contact part of eta_r against a constant mu at phi 0.15 (mechanism/friction_level),
        with the load-dependent points placed on that curve at their own mu_load."""
        v = self.values
        sliding = self.study("mechanism/sliding")
        level = sorted(self.study("mechanism/friction_level"),
                       key=lambda p: param(p, "contact.friction_coefficient"))
        v["mechanism.core_hours"] = g(sum(
            p["core_hours"] for p in sliding + level +
            self.study("mechanism/tangential_stiffness")), 2)
        v["mechanism.sliding_points"] = str(len(sliding))
        v["mechanism.level_points"] = str(len(level))

        def key(p):
            c = param(p, "contact.load_scale")
            return (param(p, "fibers.volume_fraction"), param(p, "contact.shear_rate") / c)
        rows = []
        carried = {}
        for p in sorted(sliding, key=key):
            c = param(p, "contact.load_scale")
            gamma = param(p, "contact.shear_rate")
            mu_load, ratio = average(p, "mu_load"), average(p, "friction_ratio")
            share = ratio[0] / mu_load[0] if mu_load and ratio and mu_load[0] > 0 else None
            slide = average(p, "sliding_fraction")
            phi = param(p, "fibers.volume_fraction")
            carried[(phi, c, gamma)] = (p, share)
            rows.append([g(phi), g(c), g(gamma), g(gamma / c), with_error(average(p, "eta_r")),
                         with_error(average(p, "mu_avg")), with_error(mu_load),
                         with_error(ratio), "%.0f %%" % (100 * share) if share else "-",
                         "%.1f %%" % (100 * slide[0]) if slide else "-",
                         with_error(average(p, "contacts_per_fiber"))])
        self.tables["mechanism_sliding"] = markdown_table(
            ["phi", "c", "Gamma", "Gamma / c", "eta_r", "mu_avg", "mu_load", "friction_ratio",
             "carried: friction_ratio / mu_load", "sliding contacts", "contacts per fiber"],
            rows) if rows else "(no finished point yet)"

        lrows = []
        curve = []
        frictionless = None
        for p in level:
            mu = param(p, "contact.friction_coefficient")
            contact = average(p, "eta_contact")
            slide = average(p, "sliding_fraction")
            if mu == 0.0:
                frictionless = p  # not on the curve's log axis
            elif contact:
                curve.append((mu, contact[0], contact[1]))
            lrows.append([g(mu), with_error(average(p, "eta_r")), with_error(contact),
                          with_error(average(p, "friction_ratio")),
                          "%.1f %%" % (100 * slide[0]) if slide else "-",
                          with_error(average(p, "contacts_per_fiber")),
                          with_error(average(p, "N1")), with_error(average(p, "N2")),
                          g(p["core_hours"], 2)])
        self.tables["mechanism_level"] = markdown_table(
            ["mu (constant)", "eta_r", "eta_contact", "friction_ratio", "sliding contacts",
             "contacts per fiber", "N1", "N2", "core-h"], lrows) \
            if lrows else "(no finished point yet)"

        # The load-dependent points at phi 0.15 on the constant-mu curve, at their mu_load.
        placed, verdict = [], []
        on_curve = [(gamma, p) for (phi, c, gamma), (p, _) in sorted(carried.items())
                    if abs(phi - 0.15) < 1e-9 and c > 1]
        if len(curve) >= 2:
            mus = [m for m, _, _ in curve]
            for gamma, p in on_curve:
                mu_load, contact = average(p, "mu_load"), average(p, "eta_contact")
                if not mu_load or not contact or not mus[0] <= mu_load[0] <= mus[-1]:
                    continue
                predicted = interpolate_loglin(mus, [e for _, e, _ in curve], mu_load[0])
                placed.append((mu_load[0], contact[0], contact[1]))
                verdict.append(
                    "At Gamma %s the contacts could carry mu_load = %s; the constant-mu curve "
                    "gives a contact part of %s there, against %s measured." % (
                        g(gamma), g(mu_load[0]), g(predicted), with_error(contact)))
            lo, hi = curve[0], curve[-1]
            knee = [m for m, e, _ in curve if e >= 0.9 * hi[1]]
            verdict.insert(0,
                "From mu = %s to %s the contact part grows from %s to %s; it is within 10 %% "
                "of its value at mu = %s from mu = %s on." % (
                    g(lo[0]), g(hi[0]), g(lo[1]), g(hi[1]), g(hi[0]),
                    g(knee[0]) if knee else "-"))
        if frictionless is not None and average(frictionless, "eta_r"):
            eta0 = average(frictionless, "eta_r")
            k, m = self.power_law.get(0.15, (None, None))
            paper = ", ".join("%s at Gamma %s" % (g(k * gamma ** -m), g(gamma))
                              for gamma in (100.0, 1000.0)) if k else "-"
            verdict.append(
                "Without friction eta_r is %s (its contact part %s): the floor that no friction "
                "law goes below in this code. The paper's power law at phi 0.15 gives %s." % (
                    with_error(eta0), with_error(average(frictionless, "eta_contact")), paper))
            below = [gamma for gamma in (100.0, 1000.0)
                     if k and k * gamma ** -m < eta0[0] - 2 * eta0[1]]
            if below:
                verdict.append(
                    "So at Gamma %s the paper's eta_r is below this code's frictionless "
                    "suspension: no friction law reaches it here, and what differs there is "
                    "not the friction." % " and ".join(g(x) for x in below))
        v["mechanism.verdict"] = " ".join(verdict) if verdict else (
            "Not yet determined (%d finished points)." % len(level))
        # The friction spring four times as stiff, at Gamma 1 and 10.
        springs = sorted(self.study("mechanism/tangential_stiffness"),
                         key=lambda p: (param(p, "contact.tangential_stiffness"),
                                        param(p, "contact.shear_rate")))
        v["mechanism.spring_points"] = str(len(springs))
        srows, by_ratio = [], {}
        for p in springs:
            ratio_kt = param(p, "contact.tangential_stiffness")
            mu_load, carried_now = average(p, "mu_load"), average(p, "friction_ratio")
            slide = average(p, "sliding_fraction")
            by_ratio.setdefault(ratio_kt, []).append(p)
            srows.append([g(ratio_kt), g(param(p, "contact.shear_rate")),
                          with_error(average(p, "eta_r")), with_error(average(p, "eta_contact")),
                          with_error(mu_load), with_error(carried_now),
                          "%.0f %%" % (100 * carried_now[0] / mu_load[0])
                          if mu_load and carried_now and mu_load[0] > 0 else "-",
                          "%.1f %%" % (100 * slide[0]) if slide else "-",
                          with_error(average(p, "contacts_per_fiber")), g(p["core_hours"], 2)])
        self.tables["mechanism_spring"] = markdown_table(
            ["k_t / k_n", "Gamma", "eta_r", "eta_contact", "mu_load", "friction_ratio",
             "carried", "sliding contacts", "contacts per fiber", "core-h"], srows) \
            if srows else "(no finished point yet)"
        spring_verdict = []
        for ratio_kt, pts in sorted(by_ratio.items()):
            pts = sorted(pts, key=lambda p: param(p, "contact.shear_rate"))
            if len(pts) < 2:
                continue
            a, b = average(pts[0], "eta_r"), average(pts[-1], "eta_r")
            if a and b:
                err = math.hypot(a[1], b[1])
                spring_verdict.append(
                    "At k_t / k_n = %s, eta_r is %s at Gamma %s and %s at Gamma %s (%s %%, %s "
                    "standard errors)." % (
                        g(ratio_kt), g(a[0]), g(param(pts[0], "contact.shear_rate")), g(b[0]),
                        g(param(pts[-1], "contact.shear_rate")),
                        "%+.1f" % (100 * (b[0] / a[0] - 1)),
                        g(abs(b[0] - a[0]) / err, 2) if err > 0 else "-"))
        by_gamma = {}
        for p in springs:
            by_gamma.setdefault(param(p, "contact.shear_rate"), []).append(p)
        for gamma, pts in sorted(by_gamma.items()):
            pts = sorted(pts, key=lambda p: param(p, "contact.tangential_stiffness"))
            if len(pts) < 2:
                continue
            soft, stiff = pts[0], pts[-1]
            a, b = average(soft, "eta_r"), average(stiff, "eta_r")
            ca, cb = average(soft, "eta_contact"), average(stiff, "eta_contact")
            sa, sb = average(soft, "sliding_fraction"), average(stiff, "sliding_fraction")
            if a and b and ca and cb and sa and sb:
                err = math.hypot(a[1], b[1])
                spring_verdict.append(
                    "At Gamma %s the spring %s times as stiff gives eta_r %s against %s (%s "
                    "standard errors apart) and a contact part of %s against %s, with %.1f %% of "
                    "the contacts sliding against %.1f %%." % (
                        g(gamma), g(param(stiff, "contact.tangential_stiffness") /
                                    param(soft, "contact.tangential_stiffness")),
                        g(b[0]), g(a[0]), g(abs(b[0] - a[0]) / err, 2) if err > 0 else "-",
                        g(cb[0]), g(ca[0]), 100 * sb[0], 100 * sa[0]))
        v["mechanism.spring_verdict"] = " ".join(spring_verdict) if spring_verdict else (
            "Not yet determined (%d finished points)." % len(springs))

        v["mechanism.figure"] = ""
        if len(curve) >= 2:
            blocks = ["$level << EOD\n%s\nEOD\n" % "\n".join("%r %r %r" % c for c in curve)]
            plots = ["$level using 1:2:3 with yerrorlines lw 2 title 'constant mu'"]
            if placed:
                blocks.append("$placed << EOD\n%s\nEOD\n"
                              % "\n".join("%r %r %r" % c for c in placed))
                plots.append("$placed using 1:2:3 with yerrorbars pt 7 ps 1.5 "
                             "title 'load-dependent (Gamma 1, 10), at their mu_load'")
            if frictionless is not None and average(frictionless, "eta_contact"):
                plots.append("%r lw 1 dt 2 lc 'gray' title 'without friction'"
                             % average(frictionless, "eta_contact")[0])
            self.plots.append(gnuplot_figure(
                "friction_level.png", "set termoption noenhanced\nset logscale x\n"
                "set key right center\nset yrange [0:*]\n"
                "set xlabel 'friction coefficient mu'\nset ylabel 'eta_contact'\n"
                "set title 'phi 0.15, AR 16: the contact part against the friction level'\n",
                blocks, plots))
            v["mechanism.figure"] = ("![the contact part against a constant friction "
                                     "coefficient](figures/friction_level.png)")

    def box_size(self):
        """The paper's box (full_size/phi010) beside the narrow boxes' points of the same case
        (AR 16, phi 0.10, Gamma 10 at the same c: gap8/volume_fraction, 2 x 8 x 2 L, or
        prediction/volume_fraction, 2 x 2.5 x 2 L), each narrow point's mean taken over the same
        strain window from its time series, and the paper's power law there."""
        v = self.values
        full = self.study("full_size/phi010")
        v["box.points"] = str(len(full))
        rows = []
        reduced = [p for name in ("gap8/volume_fraction", "prediction/volume_fraction")
                   for p in self.study(name)
                   if param(p, "fibers.aspect_ratio") == 16
                   and abs(param(p, "fibers.volume_fraction") - 0.10) < 1e-9]
        k, m = self.power_law[0.1]
        for p in full:
            gamma = param(p, "contact.shear_rate")
            start = param(p, "time.average_from")
            end = param(p, "time.strain")
            cells = param(p, "domain.cells")
            rows.append(["%d x %d x %d" % tuple(cells), str(p["summary"]["fibers"]["count"]),
                         "%s-%s" % (g(start), g(end)), with_error(average(p, "eta_r")),
                         with_error(average(p, "eta_contact")),
                         with_error(average(p, "mu_avg")),
                         with_error(average(p, "contacts_per_fiber")),
                         g(k * gamma ** -m), g(p["core_hours"], 2)])
            for r in reduced:
                if param(r, "contact.shear_rate") != gamma or \
                        param(r, "contact.load_scale") != param(p, "contact.load_scale"):
                    continue
                cells_r = param(r, "domain.cells")
                rows.append(["%d x %d x %d" % tuple(cells_r),
                             str(r["summary"]["fibers"]["count"]), "%s-%s" % (g(start), g(end))]
                            + [with_error(series_mean(r, n, start, end))
                               for n in ("eta_r", "eta_contact", "mu_avg",
                                         "contacts_per_fiber")]
                            + [g(k * gamma ** -m), g(r["core_hours"], 2)])
        self.tables["box"] = markdown_table(
            ["cells", "fibers", "strain window", "eta_r", "eta_contact", "mu_avg",
             "contacts per fiber", "eta_r paper", "core-h"],
            rows) if rows else "(no finished point yet)"

    def gap(self):
        """mechanism/gap: the shear-rate study's phi 0.15, Gamma 10 point in gaps of 2.5, 3.75
        and 5 L. A plug sheared in wall layers of a fixed thickness gives an apparent eta_r in
        proportion to the gap (the wall speed Ly/2 over the layers); a flowing suspension the
        same eta_r in every gap. And the plugs among every prediction point whose core shear
        rate is known."""
        v = self.values
        gap = lambda p: param(p, "domain.size")[1]
        plain = sorted(self.study("mechanism/gap"), key=gap)
        stepped = sorted(self.study("mechanism/gap_substeps"), key=gap)
        # The calibration's volume fraction in the reduced and the paper's gap.
        lean = sorted(self.study("mechanism/gap_phi010"), key=gap)
        v["gap.points"] = str(len(plain) + len(stepped) + len(lean))
        v["gap.core_hours"] = g(sum(p["core_hours"] for p in plain + stepped + lean), 2)
        stopped = ["%s L gap, phi %s, %d sub-step%s: stopped at strain %s (%s)." % (
            g(gap(p)), g(param(p, "fibers.volume_fraction")), m, "" if m == 1 else "s",
            g(strain), diagnosis)
            for name, m in (("mechanism/gap", 1), ("mechanism/gap_substeps", 2),
                            ("mechanism/gap_phi010", 2))
            for p, strain, diagnosis in self.stopped_points(name)]
        v["gap.stopped"] = ("Stopped on an instability: " + " ".join(stopped)) if stopped else ""
        rows = []
        for p in plain + stepped + lean:
            ly = param(p, "domain.size")[1]
            eta = average(p, "eta_r")
            rows.append([g(param(p, "fibers.volume_fraction")), g(ly),
                         str(param(p, "coupling.substeps")),
                         "%s-%s" % (g(p["summary"].get("averaging", {}).get("from")),
                                    g(p["summary"].get("strain"))),
                         "%d x %d x %d" % tuple(param(p, "domain.cells")),
                         str(p["summary"]["fibers"]["count"]), with_error(eta),
                         with_error(average(p, "eta_contact")), core_text(p),
                         g(ly / (2 * eta[0])) if eta else "-",
                         with_error(average(p, "mu_avg")),
                         with_error(average(p, "contacts_per_fiber")), g(p["core_hours"], 2)])
        self.tables["gap"] = markdown_table(
            ["phi", "gap Ly / L", "sub-steps", "window", "cells", "fibers", "eta_r",
             "eta_contact", "core shear rate",
             "layer Ly / (2 eta_r)", "mu_avg", "contacts per fiber", "core-h"], rows) if rows else \
            "(no finished point yet)"
        # One verdict per volume fraction, over the gaps of one kind: the sub-stepped runs
        # once two of them have finished (at dt 1e-4 alone the 5 L gap stops), else the
        # plain ones.
        verdicts = []
        # phi 0.10: until its reduced gap has run in 2 sub-steps too, the reduced gap's point
        # of mechanism/core (the same case in 1 sub-step).
        if len(lean) == 1 and gap(lean[0]) > 2.5:
            reduced010 = [p for p in self.study("mechanism/core")
                          if abs(gap(p) - 2.5) < 1e-9 and all(
                              param_or(p, k) == param_or(lean[0], k)
                              for k in ("fibers.volume_fraction", "contact.shear_rate",
                                        "contact.load_scale", "fibers.aspect_ratio"))]
            lean = reduced010[:1] + lean
        for phi_points in ((stepped if len(stepped) >= 2 else plain), lean):
            if len(phi_points) >= 2:
                verdicts.append(self.gap_verdict(phi_points))
        v["gap.verdict"] = " ".join(verdicts) if verdicts else (
            "Fewer than two gaps have finished: nothing to compare yet.")
        # The velocity profiles: the gap points, and the finished prediction points with the
        # lowest and the highest core shear rate, y / Ly against u / (Ly / 2).
        shown = [(p, "phi %s, gap %s L" % (g(param(p, "fibers.volume_fraction")), g(gap(p))))
                 for p in stepped + lean
                 if os.path.isfile(os.path.join(p["path"], "profile.csv"))]
        ranked = []
        for root, dirs, files in sorted(os.walk(os.path.join(self.results, "prediction"))):
            if "sweep.toml" in files:
                for p in read_points(root):
                    entry, _ = core_shear(p)
                    if entry and os.path.isfile(os.path.join(p["path"], "profile.csv")):
                        ranked.append((entry[0], os.path.relpath(root, self.results), p))
        ranked.sort(key=lambda r: r[0])
        for rate, study, p in ranked[:1] + ranked[-1:] if len(ranked) > 1 else ranked:
            shown.append((p, "%s (core %s)" % (case_label(p), g(rate, 2))))
        v["gap.figure"] = ""
        if shown:
            blocks, plots = [], []
            for i, (p, title) in enumerate(shown):
                with open(os.path.join(p["path"], "profile.csv")) as f:
                    prof = [(float(r["y"]), float(r["u"])) for r in csv.DictReader(f)]
                ly = len(prof) * (prof[1][0] - prof[0][0])
                blocks.append("$p%d << EOD\n%s\nEOD\n" % (i, "\n".join(
                    "%r %r" % (u / (0.5 * ly), y / ly) for y, u in prof)))
                plots.append("$p%d using 1:2 with linespoints lw 2 title '%s'" % (i, title))
            blocks.append("set parametric\n")
            plots.append("t, (t + 1) / 2 with lines dt 2 lc 'black' title 'Couette'")
            self.plots.append(gnuplot_figure(
                "gap_profiles.png", "set termoption noenhanced\nset trange [-1:1]\n"
                "set key bottom right\nset xlabel 'u / (Ly / 2)'\nset ylabel 'y / Ly'\n"
                "set title 'The mean velocity across the gap at the end of a run'\n",
                blocks, plots))
            v["gap.figure"] = ("![the mean velocity profile across the gap]"
                               "(figures/gap_profiles.png)")
        # The prediction points run again for their core shear rate (mechanism/core, and the
        # gap study's 2.5 L point), beside the first run of the same case.
        originals = [p for name in ("prediction/shear_rate", "prediction/volume_fraction",
                                    "calibration/phi010")
                     for p in self.study(name)]

        def same_case(a, b):
            keys = ("fibers.aspect_ratio", "fibers.volume_fraction", "contact.shear_rate",
                    "contact.load_scale", "contact.friction", "coupling.substeps",
                    "domain.cells")
            return all(param_or(a, k) == param_or(b, k) for k in keys)
        reruns = self.study("mechanism/core") + self.study("mechanism/core_calibration") + [
            p for p in plain if abs(gap(p) - 2.5) < 1e-9]
        rerun_rows = []
        for p in sorted(reruns, key=lambda p: (param(p, "fibers.volume_fraction"),
                                                param(p, "contact.shear_rate") /
                                                param(p, "contact.load_scale"))):
            first = next((o for o in originals if same_case(o, p)), None)
            e1 = average(first, "eta_r") if first else None
            e2 = average(p, "eta_r")
            if e1 and e2:
                err = math.hypot(e1[1], e2[1])
                same = "%s standard errors" % g(abs(e1[0] - e2[0]) / err, 2) if err > 0 else \
                    ("identical" if e1[0] == e2[0] else "-")
            else:
                same = "-"
            rerun_rows.append([g(param(p, "fibers.volume_fraction")),
                               g(param(p, "contact.load_scale")),
                               g(param(p, "contact.shear_rate")),
                               g(param(p, "contact.shear_rate") / param(p, "contact.load_scale")),
                               with_error(e1),
                               with_error(e2), same, core_text(p),
                               with_error(average(p, "mu_avg")),
                               with_error(average(p, "sliding_fraction")),
                               g(p["core_hours"], 2)])
        self.tables["core_reruns"] = markdown_table(
            ["phi", "c", "Gamma", "Gamma / c", "eta_r, first run", "eta_r, run again", "apart",
             "core shear rate",
             "mu_avg", "sliding contacts", "core-h"], rerun_rows) if rerun_rows else \
            "(no finished point yet)"
        v["gap.reruns"] = str(len(rerun_rows))
        # The calibration curve's points run again: which of them are plugs.
        cal = sorted(self.study("mechanism/core_calibration"),
                     key=lambda p: param(p, "contact.shear_rate") / param(p, "contact.load_scale"))
        if cal:
            v["gap.calibration"] = (
                "Run again with the column core_shear_rate (\"A plug in the gap\" below), the "
                "curve at phi 0.10 is %s: so the ceiling of the curve, and with it the fitted c, "
                "is in part the stress of a plug's wall layers, not of a flowing suspension." % (
                    "; ".join("at Gamma / c = %s a %s (core shear rate %s)" % (
                        g(param(p, "contact.shear_rate") / param(p, "contact.load_scale")),
                        "plug" if is_plug(p) else "flow", with_error(core_shear(p)[0], 2))
                        for p in cal)))
            if not any(is_plug(p) for p in cal):
                v["gap.calibration"] = (
                    "Run again with the column core_shear_rate, the curve at phi 0.10 shears "
                    "across its gap at the Gamma / c tested (\"A plug in the gap\" below).")
        else:
            v["gap.calibration"] = ""
        reduced = [p for p in plain + stepped if abs(gap(p) - 2.5) < 1e-9]
        if not reduced or core_shear(reduced[0])[0] is None:
            v["gap.phi015"] = ("Whether the middle of the gap shears at phi 0.15 is measured in "
                               "\"A plug in the gap\" below (not yet finished).")
        else:
            entry = core_shear(reduced[0])[0]
            if entry[0] < PLUG_BELOW:
                v["gap.phi015"] = (
                    "The phi 0.15, Gamma 10 point run again with the column core_shear_rate "
                    "(\"A plug in the gap\" below) is a plug: the middle half of its gap shears "
                    "at %s gamma_dot. So the plateau is also a plug's: its sticking contacts hold "
                    "the middle of the gap rigid, the walls shear only the layers beside it, and "
                    "no friction coefficient above the one that locks the network changes "
                    "that stress." % with_error(entry, 2))
            else:
                v["gap.phi015"] = (
                    "The phi 0.15, Gamma 10 point run again with the column core_shear_rate "
                    "(\"A plug in the gap\" below) shears across its gap (%s gamma_dot in the "
                    "middle half): the plateau is the contacts', not a plug's." %
                    with_error(entry, 2))
        cases = {}
        for root, dirs, files in sorted(os.walk(os.path.join(self.results, "prediction"))):
            if "sweep.toml" not in files:
                continue
            for p in read_points(root):
                x = is_plug(p)
                if x is not None:
                    cases[case_label(p)] = x
        plugs = [label for label, x in sorted(cases.items()) if x]
        v["gap.paper"] = self.paper_as_plugs(stepped + lean)
        self.contact_count()
        v["gap.plugs"] = (
            "Of the %d prediction cases whose core shear rate is known (the column, or the final "
            "profile.csv), %d are plugs (core shear rate below %s): %s." % (
                len(cases), len(plugs), g(PLUG_BELOW), "; ".join(plugs) or "none"))

    def paper_as_plugs(self, gap_points):
        """The paper's eta_r read as plugs: in a gap Ly a plug sheared in fluid layers of
        thickness delta at each wall gives eta_r = Ly / (2 delta), so each of the paper's
        values has its delta = Ly / (2 eta_r), to set beside this code's plugs' layers and
        its wall force's range. A reading, not a result: it says which of the paper's points
        a plug of this code's kind could give."""
        base = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                            "examples", "studies", "full", "base.toml")
        try:
            import tomllib
            with open(base, "rb") as f:
                paper_gap = float(tomllib.load(f)["domain"]["size"][1])
        except (ImportError, OSError, KeyError):
            return ""
        plugs = [p for p in gap_points if is_plug(p) and average(p, "eta_r")]
        if not plugs or 0.15 not in self.power_law:
            return ""
        ours = [param(p, "domain.size")[1] / (2 * average(p, "eta_r")[0]) for p in plugs]
        try:
            cutoff = param(plugs[0], "walls.cutoff")
        except KeyError:
            return ""
        rows = []
        for phi, (k, m) in sorted(self.power_law.items()):
            layers = ["%s L at Gamma %s" % (g(paper_gap / (2 * k * gamma ** -m), 2), g(gamma))
                      for gamma in (1.0, 10.0, 1000.0)]
            rows.append("phi %s: %s" % (g(phi), ", ".join(layers)))
        k, m = self.power_law[0.15]
        top = paper_gap / (2 * k)
        return (
            "Read as plugs, the paper's values (its power laws, in its %s L gap) would need wall "
            "layers of Ly / (2 eta_r) = %s. Its highest eta_r, %s at phi 0.15 and Gamma 1, is "
            "the stress of a plug in layers of %s L: about the range of this code's wall force "
            "(%s L, walls.cutoff), and %s thinner than the layers of this code's plugs (%s L, "
            "the gaps above). That the paper's phi 0.15, Gamma 1 point was such a plug is a hypothesis "
            "these numbers allow, not a result; the paper's other points would need layers "
            "of %s L or more, so they are not plugs of this kind." % (
                g(paper_gap), "; ".join(rows), g(k), g(top, 3), g(cutoff),
                "-".join(dict.fromkeys("%.0f" % (100 * (1 - top / x))
                                       for x in (min(ours), max(ours)))) + " %",
                "-".join(dict.fromkeys(g(x, 2) for x in sorted(ours))),
                g(min(paper_gap / (2 * kk * gg ** -mm)
                      for phi, (kk, mm) in self.power_law.items()
                      for gg in (1.0, 10.0, 1000.0) if not (phi == 0.15 and gg == 1.0)), 2)))

    def contact_count(self):
        """Every committed point whose core shear rate and contact averages are known, by its
        constraint ratio (constraint_ratio): does Maxwell's count of the contact network tell
        the plugs from the flows?"""
        v = self.values
        seen, rows, flows, plugs = set(), [], [], []
        for root, dirs, files in sorted(os.walk(self.results)):
            if "sweep.toml" not in files:
                continue
            for p in read_points(root):
                ratio, plug = constraint_ratio(p), is_plug(p)
                if ratio is None or plug is None:
                    continue
                # A point that two studies share (--reuse), or two that are one run (the
                # constant-mu points at two Gamma): the same averages, counted once.
                key = (g(average(p, "contacts_per_fiber")[0], 6),
                       g(average(p, "sliding_fraction")[0], 6), core_text(p))
                if key in seen:
                    continue
                seen.add(key)
                label = "%s, %s" % (case_label(p), "x".join(
                    g(x) for x in param(p, "domain.size")))
                if plug:
                    plugs.append((ratio, label))
                else:
                    flows.append((ratio, label, flow_word(p)))
                rows.append((ratio, [os.path.relpath(root, self.results), label,
                                     with_error(average(p, "contacts_per_fiber")),
                                     with_error(average(p, "sliding_fraction"), 2),
                                     g(ratio, 3), core_text(p)]))
        rows.sort(key=lambda r: r[0])
        self.tables["contact_count"] = markdown_table(
            ["study", "case, box / L", "contacts per fiber z", "sliding share s",
             "z (3 - 2 s) / 10", "core shear rate"], [r for _, r in rows]) if rows else \
            "(no point with both yet)"
        if not flows or not plugs:
            v["gap.count"] = ("Plugs and flows are not both among these points yet: nothing "
                              "to separate.")
            return
        # The count's own threshold, 1, not one fitted to these points.
        odd = ["%s (%s, a plug)" % (label, g(x, 3)) for x, label in plugs if x < 1.0] + \
              ["%s (%s, %s)" % (label, g(x, 3), word) for x, label, word in flows if x >= 1.0]
        text = ("Of the %d plugs, %d have a ratio of 1 or more; of the %d points that are not "
                "plugs, %d a ratio below 1." % (len(plugs), sum(1 for x, _ in plugs if x >= 1.0), len(flows),
                             sum(1 for x, _, _ in flows if x < 1.0)))
        text += (" So the count tells them apart at its own threshold, without exception." if
                 not odd else " The exceptions: %s." % "; ".join(odd))
        v["gap.count"] = text

    def gap_verdict(self, points):
        """What the gaps of one case (one volume fraction, one sub-step count, sorted by the
        gap) say: the eta_r of the narrowest and the widest gap, and whether the middle of the
        gap is a plug in each."""
        a, b = points[0], points[-1]
        ea, eb = average(a, "eta_r"), average(b, "eta_r")
        la, lb = param(a, "domain.size")[1], param(b, "domain.size")[1]
        plugs = [is_plug(p) for p in points]
        ratio = eb[0] / ea[0]
        steps = sorted({param(p, "coupling.substeps") for p in points})
        text = ("At phi %s in %s sub-step%s, from a gap of %s L to %s L (x %s) eta_r goes from "
                "%s to %s (x %s)." % (g(param(a, "fibers.volume_fraction")),
                                      " and ".join(str(x) for x in steps),
                                      "" if steps == [1] else "s", g(la), g(lb), g(lb / la),
                                      with_error(ea), with_error(eb), g(ratio)))
        if all(x is True for x in plugs):
            layers = [param(p, "domain.size")[1] / (2 * average(p, "eta_r")[0]) for p in points]
            try:
                cutoff = g(param(points[0], "walls.cutoff"))
            except KeyError:
                cutoff = "-"
            share = ratio / (lb / la)
            text += (" The middle of the gap is a plug in every gap, and eta_r grows with "
                     "the gap, %s: the walls shear only the layers beside the plug, and "
                     "eta_r here is their stress, a property of the gap and of the walls, "
                     "not a viscosity of the suspension. With the core at rest a layer of "
                     "fluid alone would carry that stress at a thickness of Ly / (2 eta_r) = "
                     "%s L at each wall, against the %s L within which the wall force pushes "
                     "the fiber points away (walls.cutoff)." % (
                         "in proportion" if abs(share - 1) < 0.1 else
                         ("less than in proportion" if share < 1 else "more than in proportion"),
                         "-".join(dict.fromkeys(g(x, 2) for x in layers)), cutoff))
        elif all(x is False for x in plugs):
            text += (" The middle of the gap shears in every gap: the suspension flows, "
                     "and eta_r %s with the gap." % (
                         "does not change" if abs(eb[0] - ea[0]) <= 2 * math.hypot(ea[1], eb[1])
                         or abs(ratio - 1) < 0.1 else "changes"))
        else:
            text += " The plug is in some gaps only (%s)." % ", ".join(
                "%s L: %s" % (g(param(p, "domain.size")[1]), flow_word(p)) for p in points)
        flowing = [p for p, x in zip(points, plugs) if x is False]
        if flowing and not all(x is False for x in plugs):
            p = flowing[-1]
            phi = round(param(p, "fibers.volume_fraction"), 4)
            if flow_word(p) == "flows":
                text += (" Where the middle of the gap shears (%s L), eta_r = %s is a viscosity "
                         "of the suspension" % (g(param(p, "domain.size")[1]),
                                                with_error(average(p, "eta_r"))))
            else:
                text += (" In the %s L gap the middle shears only in part (%s of Couette flow's "
                         "rate): eta_r = %s is not yet the suspension's viscosity "
                         "alone" % (g(param(p, "domain.size")[1]),
                                    with_error(core_shear(p)[0], 2),
                                    with_error(average(p, "eta_r"))))
            if phi in self.power_law and param(p, "contact.load_scale") != 1.0:
                k, m = self.power_law[phi]
                gamma = param(p, "contact.shear_rate")
                paper = k * gamma ** -m
                text += ("; the paper's power law gives %s at phi %s, Gamma %s (%+.0f %%)" % (
                    g(paper), g(phi), g(gamma), 100 * (average(p, "eta_r")[0] / paper - 1)))
            text += "."
        return text

    def box(self):
        """mechanism/box: the plug's cases in a box twice as wide in x and z (the gap kept),
        beside the same case in the reduced box's width. A plug that a few fibers hold through
        the periodic images of a narrow box goes in a wide one; a plug of the gap and the walls
        stays, with the same eta_r."""
        v = self.values
        wide = sorted(self.study("mechanism/box"),
                      key=lambda p: param(p, "fibers.volume_fraction"))
        v["width.points"] = str(len(wide))
        v["width.core_hours"] = g(sum(p["core_hours"] for p in wide), 2)
        # The narrow box's point of each case: the same case run with the core shear rate
        # column (mechanism/gap_substeps' 2.5 L gap, mechanism/core), sub-stepped where it can.
        narrow_pool = self.study("mechanism/gap_substeps") + self.study("mechanism/core")

        def narrow_of(p):
            def same(o):
                return (param(o, "domain.size")[0] == 2.0 and param(o, "domain.size")[1] ==
                        param(p, "domain.size")[1] and
                        all(param_or(o, k) == param_or(p, k) for k in (
                            "fibers.aspect_ratio", "fibers.volume_fraction",
                            "contact.shear_rate", "contact.load_scale", "contact.friction")))
            found = sorted((o for o in narrow_pool if same(o)),
                           key=lambda o: -param(o, "coupling.substeps"))
            return found[0] if found else None
        rows, verdicts = [], []
        for p in wide:
            for o, label in ((narrow_of(p), "narrow"), (p, "wide")):
                if o is None:
                    continue
                size = param(o, "domain.size")
                rows.append([g(param(o, "fibers.volume_fraction")),
                             "%s x %s x %s" % tuple(g(x) for x in size),
                             str(o["summary"]["fibers"]["count"]),
                             str(param(o, "coupling.substeps")),
                             with_error(average(o, "eta_r")),
                             with_error(average(o, "eta_contact")), core_text(o),
                             with_error(average(o, "mu_avg")),
                             with_error(average(o, "contacts_per_fiber")),
                             g(o["core_hours"], 2)])
            o = narrow_of(p)
            if o is None or is_plug(p) is None or is_plug(o) is None:
                continue
            phi = g(param(p, "fibers.volume_fraction"))
            e_w, e_n = average(p, "eta_r"), average(o, "eta_r")
            # The core shear rates and eta_r, wide and narrow, as every verdict gives them.
            seen = {"phi": phi, "core_w": with_error(core_shear(p)[0], 2),
                    "core_n": with_error(core_shear(o)[0], 2), "eta_w": with_error(e_w),
                    "eta_n": with_error(e_n)}
            if is_plug(o) and not is_plug(p) and core_shear(p)[0][0] < PARTLY_BELOW:
                text = ("At phi %(phi)s the middle of the gap shears a little faster in the "
                        "wide box than in the narrow one (core shear rate %(core_w)s against "
                        "%(core_n)s), in both far below Couette flow's 1: widening the box does "
                        "not free the middle of the gap. eta_r %(eta_w)s wide against %(eta_n)s "
                        "narrow.")
            elif is_plug(o) and not is_plug(p):
                text = ("At phi %(phi)s the narrow box's plug flows in the wide one (core shear "
                        "rate %(core_w)s against %(core_n)s): the plug was held through the "
                        "periodic images of the 2 L box, and the wide box's eta_r, %(eta_w)s "
                        "against %(eta_n)s, is the suspension's.")
            elif is_plug(o) and is_plug(p):
                err = math.hypot(e_w[1], e_n[1])
                seen["apart"] = g(abs(e_w[0] - e_n[0]) / err if err > 0 else float("inf"), 2)
                seen["change"] = "%+.0f %%" % (100 * (e_w[0] / e_n[0] - 1))
                text = ("At phi %(phi)s the middle of the gap is a plug in both widths (core "
                        "shear rate %(core_w)s wide, %(core_n)s narrow), and eta_r is %(eta_w)s "
                        "wide against %(eta_n)s narrow (%(apart)s standard errors apart, "
                        "%(change)s): the plug belongs to the gap and the walls, not to the "
                        "box's width.")
            elif not is_plug(o) and not is_plug(p):
                text = ("At phi %(phi)s the middle of the gap shears in both widths (core shear "
                        "rate %(core_w)s wide, %(core_n)s narrow); eta_r %(eta_w)s wide against "
                        "%(eta_n)s narrow.")
            else:
                text = ("At phi %(phi)s the wide box is a plug where the narrow one shears "
                        "(core shear rate %(core_w)s wide, %(core_n)s narrow): eta_r %(eta_w)s "
                        "against %(eta_n)s.")
            verdicts.append(text % seen)
        self.tables["box_width"] = markdown_table(
            ["phi", "box / L", "fibers", "sub-steps", "eta_r", "eta_contact", "core shear rate",
             "mu_avg", "contacts per fiber", "core-h"], rows) if rows else \
            "(no finished point yet)"
        v["width.verdict"] = " ".join(verdicts) if verdicts else (
            "No case has finished in both widths yet: nothing to compare.")

    # -----------------------------------------------------------------------------------------
    # The findings, computed

    # The findings tables, each computed from one gap's studies: {table: (its calibration
    # curve, the suffix of its studies' report keys in SHEAR_RATE_STUDIES,
    # VOLUME_FRACTION_STUDIES, ROUGHNESS_STUDIES, RIGIDITY_STUDIES and FRICTION_STUDIES)}.
    FINDINGS = {"findings": ("calibration/phi010", ""),
                "findings_gap8": ("calibration/gap8", "_gap8")}

    @staticmethod
    def prediction_c(fits):
        """The load scale of the prediction points with the shear-rate fits {(c, phi): fit}
        (the calibrated one), or None."""
        cs = sorted({key[0] for key in fits if key[0] != 1.0})
        return cs[-1] if cs else None

    def finding_shear_rate_fits(self, fits):
        c = self.prediction_c(fits)
        fits = sorted((phi, f) for (cc, phi), f in fits.items() if cc == c)
        if len(fits) < 2:
            return None
        rises_k = trend([(phi, (f["k"][0], f["k"][1], False)) for phi, f in fits], +1)
        rises_m = trend([(phi, (f["m"][0], f["m"][1], False)) for phi, f in fits], +1)
        text = ", ".join("phi %s: k %s, m %s" % (g(phi), g(f["k"][0]), g(f["m"][0]))
                         for phi, f in fits)
        return "%s at c = %s (%s)" % (
            "yes" if rises_k and rises_m else "k %s, m %s" % (
                "rises" if rises_k else "does not rise", "rises" if rises_m else "does not rise"),
            g(c), text)

    def finding_contact_share(self, shear_rate, points):
        """Finding 5 over every committed point above phi 0.05 at the calibrated c: `points`
        (the volume-fraction study's), and the shear-rate study (groups, fits) with its
        calibration curve's points in the window."""
        groups, fits = shear_rate
        c = self.prediction_c(fits)
        points = list(points)
        for (cc, phi), rows in groups.items():
            if cc == c:
                points += [p for _, p, _ in rows]
        shares = []
        for p in points:
            if param(p, "fibers.volume_fraction") <= 0.05 + 1e-9:
                continue
            eta, contact = average(p, "eta_r"), average(p, "eta_contact")
            if eta and contact and eta[0] > 1:
                shares.append(contact[0] / (eta[0] - 1))
        if not shares:
            return None
        return ("%s: the contact part is %.0f-%.0f %% of eta_r - 1 at phi > 0.05 (%d points at "
                "c = %s)" % ("yes" if min(shares) > 0.5 else "not everywhere", 100 * min(shares),
                             100 * max(shares), len(shares), g(c)))

    @staticmethod
    def finding_per_ar(groups, name, what):
        """Whether `name` rises with phi in each aspect ratio's group {AR: [(phi, point)]}."""
        if not groups:
            return None
        verdicts = []
        for ar, rows in sorted(groups.items()):
            t = trend([(phi, average(p, name)) for phi, p in rows], +1)
            if t is not None:
                verdicts.append((ar, t))
        if not verdicts:
            return None
        yes = [ar for ar, t in verdicts if t]
        tested = ", ".join(g(a) for a, _ in verdicts)
        if len(yes) == len(verdicts):
            return "yes: %s rises with phi at every AR tested (%s)" % (what, tested)
        if not yes:
            return "no: %s does not rise with phi at any AR tested (%s)" % (what, tested)
        return "partly: %s rises with phi at AR %s of the AR tested (%s)" % (
            what, ", ".join(g(a) for a in yes), tested)

    def finding_phi_m_ar(self, groups, ar_fits):
        fits = [(ar, f[0]) for ar, f in sorted(ar_fits.items()) if f[0] and "error" not in f[0]]
        if len(fits) < 2:
            return None
        falls = trend([(ar, (f["phi_m"][0], f["phi_m"][1], False)) for ar, f in fits], -1)
        return "%s: phi_m %s at AR %s%s" % (
            "yes" if falls else "no", ", ".join(g(f["phi_m"][0]) for _, f in fits),
            ", ".join(str(ar) for ar, _ in fits), self.plug_note(groups))

    @staticmethod
    def plug_note(groups):
        """'; N of the M points fitted are plugs ...' where the groups {key: [(x, point)]}
        hold points whose middle does not shear (is_plug), else ''."""
        flags = [is_plug(p) for rows in groups.values() for _, p in rows]
        plugs = sum(1 for x in flags if x)
        if not plugs:
            return ""
        return ("; but %d of the %d points fitted are plugs (\"A plug in the gap\" above), "
                "whose eta_r is the stress of the wall layers, not a viscosity" % (
                    plugs, len(flags)))

    def finding_collapse(self, groups, ar_fits):
        devs = []
        for ar, (fixed, _) in ar_fits.items():
            if fixed and "error" not in fixed:
                for phi, p in groups[ar]:
                    e = average(p, "eta_r")
                    law = fixed["alpha"][0] / (1 - phi / fixed["phi_m"][0])
                    devs.append(abs(e[0] / law - 1))
        if len(ar_fits) < 2 or not devs:
            return None
        return ("eta_r / alpha against phi / phi_m, with each AR's own fit: within %.0f %% of "
                "1 / (1 - phi / phi_m) at every point%s" % (100 * max(devs),
                                                            self.plug_note(groups)))

    @staticmethod
    def finding_roughness(points, roughness_fits):
        """Findings 10 and 13 from the roughness study's points and fits."""
        if not points:
            return None, None
        parts10, parts13 = [], []
        by = {}
        for p in points:
            by.setdefault((param(p, "contact.shear_rate"), param(p, "fibers.volume_fraction")),
                          []).append((param(p, "contact.roughness"), p))
        for (gamma, phi), rows in sorted(by.items()):
            rows.sort(key=lambda r: r[0])
            if len(rows) < 2:
                continue
            t = trend([(e, average(p, "eta_r")) for e, p in rows], +1)
            parts10.append("eta_r %s with eps_r at Gamma %s, phi %s" % (
                "rises" if t else "does not rise", g(gamma), g(phi)))
            if abs(gamma - 10.0) < 1e-9 and abs(phi - 0.15) < 1e-9:
                n1 = trend([(e, average(p, "N1")) for e, p in rows], +1)
                n2 = [average(p, "N2") for _, p in rows]
                flat = n2[0] and n2[-1] and abs(n2[-1][0] - n2[0][0]) <= 2 * math.hypot(
                    n2[0][1], n2[-1][1])
                parts13.append("N1 %s, N2 %s (Gamma 10, phi 0.15)" % (
                    "rises" if n1 else "does not rise", "flat" if flat else "not flat"))
        fits = [(e, f[0]) for e, f in sorted(roughness_fits.items())
                if f[0] and "error" not in f[0]]
        if len(fits) >= 2:
            falls = trend([(e, (f["phi_m"][0], f["phi_m"][1], False)) for e, f in fits], -1)
            parts10.append("phi_m %s (%s)" % ("falls" if falls else "does not fall",
                                              ", ".join(g(f["phi_m"][0]) for _, f in fits)))
        return ("; ".join(parts10) or None), ("; ".join(parts13) or None)

    @staticmethod
    def finding_rigidity(points):
        """Findings 11 and 12 from the bending-rigidity study's points."""
        if not points:
            return None, None
        by = {}
        for p in points:
            by.setdefault(param(p, "contact.shear_rate"), []).append(
                (param(p, "fibers.bending_rigidity"), p))
        parts11, parts12 = [], []
        signs = all(average(p, "N1") and average(p, "N2") and average(p, "N1")[0] > 0 >
                    average(p, "N2")[0] and abs(average(p, "N2")[0]) < average(p, "N1")[0]
                    for p in points)
        parts12.append("N1 > 0 > N2 with |N2| < |N1| at %s point" % (
            "every" if signs else "not every"))
        for gamma, rows in sorted(by.items()):
            rows.sort(key=lambda r: r[0])
            if len(rows) < 2:
                continue
            t = trend([(b, average(p, "eta_r")) for b, p in rows], +1)
            parts11.append("eta_r %s with B~ at Gamma %s" % ("rises" if t else "does not rise",
                                                             g(gamma)))
            n1 = trend([(b, average(p, "N1")) for b, p in rows], -1)
            parts12.append("N1 %s with B~ at Gamma %s" % ("falls" if n1 else "does not fall",
                                                         g(gamma)))
        return ("; ".join(parts11) or None), ("; ".join(parts12) or None)

    @staticmethod
    def finding_constant_friction(points):
        """Finding 4 from the constant-friction study's points, sorted by Gamma."""
        values = [average(p, "eta_r") for p in points if average(p, "eta_r")]
        if len(values) < 2:
            return None
        spread = max(v[0] for v in values) / min(v[0] for v in values) - 1
        return "%s: eta_r %s at Gamma %s (relative spread %s)" % (
            "yes" if spread < 1e-9 else "no", ", ".join(g(v[0], 6) for v in values),
            ", ".join(g(param(p, "contact.shear_rate")) for p in points), g(spread, 2))

    def findings(self, table="findings"):
        """The paper's findings against the results so far, from the studies of one gap
        (FINDINGS, their state from build): each computed where the data exist, else 'not yet
        run'. The table goes under `table`; returns {finding number: computed text}."""
        calibration, suffix = self.FINDINGS[table]

        def state(kind):
            return self.state[kind + suffix]
        points = self.study(calibration)
        cal_rows = sorted(((param(p, "contact.shear_rate"), p) for p in points),
                          key=lambda r: r[0])

        def along_gamma(name, sign, digits=3):
            """Finding on the calibration curve: name against Gamma / c."""
            vals = [(x, average(p, name)) for x, p in cal_rows if average(p, name)]
            if len(vals) < 3:
                return None
            if trend(vals, sign):
                verdict = "yes"
            elif trend(vals, -sign):
                verdict = "no: the opposite"
            else:
                verdict = "no: no significant trend"
            return "%s at phi 0.10 (calibration): %s %s at Gamma / c = %s to %s at %s" % (
                verdict, name, g(vals[0][1][0], digits), g(vals[0][0]), g(vals[-1][1][0], digits),
                g(vals[-1][0]))

        rows = [["1", "eta_r falls with Gamma and plateaus", along_gamma("eta_r", -1)],
                ["3", "mu_avg falls with Gamma", along_gamma("mu_avg", -1)],
                ["7", "end-to-end distance rises with Gamma", along_gamma("end_to_end", +1, 4)]]
        rows = [[n, t, f or "not yet run (its study has too few committed points)"]
                for n, t, f in rows]
        groups, ar_fits = state("volume_fraction")
        f10, f13 = self.finding_roughness(*state("roughness"))
        f11, f12 = self.finding_rigidity(state("rigidity"))
        # Finding 5 reads the volume-fraction study's first sweep (VOLUME_FRACTION_STUDIES).
        first_sweep = self.study(self.VOLUME_FRACTION_STUDIES["volume_fraction" + suffix][0][0])
        computed = [
            ("2", "k and m rise with phi", self.finding_shear_rate_fits(state("shear_rate")[1])),
            ("4", "constant mu: eta_r independent of Gamma",
             self.finding_constant_friction(state("friction"))),
            ("5", "contact stress dominates for phi > 5 %",
             self.finding_contact_share(state("shear_rate"), first_sweep)),
            ("6", "contacts grow with phi",
             self.finding_per_ar(groups, "contacts_per_fiber", "contacts per fiber")),
            ("8", "orbit constant grows with phi",
             self.finding_per_ar(groups, "orbit_constant", "the orbit constant")),
            ("9", "phi_m falls with AR, beta = 1", self.finding_phi_m_ar(groups, ar_fits)),
            ("10", "phi_m falls and eta_r rises with roughness", f10),
            ("11", "eta_r rises with B", f11),
            ("12", "N1 > 0 > N2, |N2| < |N1|, both fall with B", f12),
            ("13", "N1 rises with roughness, N2 flat", f13),
            ("14", "phi / phi_m collapses eta_r", self.finding_collapse(groups, ar_fits))]
        for number, text, found in computed:
            rows.append([number, text,
                         found if found else "not yet run (its study has too few committed "
                         "points)"])
        rows.sort(key=lambda r: int(r[0]))
        self.tables[table] = markdown_table(["#", "paper", "here"], rows)
        return {r[0]: r[2] for r in rows}

    def windows(self):
        """The averaging windows of every stored study: how many blocks of the correlation
        time each point's eta_r window holds (summary.json's blocking), the points whose
        window is too short for a reliable error bar, and the drift test on five batch means
        (batch_drift), which runs where the blocking keeps too few blocks for the code's own."""
        rows = []
        flagged = []
        total = short = 0
        for root, dirs, files in sorted(os.walk(self.results)):
            if "sweep.toml" not in files:
                continue
            points = read_points(root)
            if not points:
                continue
            blocks, drifting, untested = [], [], 0
            for p in points:
                entry = p["summary"].get("averages", {}).get("eta_r", {})
                if entry.get("blocks"):
                    blocks.append(entry["blocks"])
                if entry.get("too_short"):
                    short += 1
                test = batch_drift(p)
                if test is None:
                    untested += 1
                elif test[1] or entry.get("drifting"):
                    drifting.append(p)
                total += 1
            name = os.path.relpath(root, self.results)
            flagged += [(name, p) for p in drifting]
            rows.append([name, str(len(points)),
                         "%d-%d" % (min(blocks), max(blocks)) if blocks else "-",
                         str(sum(1 for b in blocks if b < 10)),
                         ", ".join(p["dir"].split("_", 2)[-1] for p in drifting) or "none",
                         str(untested)])
        self.tables["windows"] = markdown_table(
            ["study", "points", "blocks of eta_r", "fewer than 10 blocks",
             "eta_r drifts (p < 0.01)", "too few rows to test"], rows) if rows else "(none)"
        v = self.values
        v["windows.points"] = str(total)
        v["windows.short"] = str(short)
        v["windows.drifting"] = str(len(flagged))

    def studies_status(self):
        rows = []
        base = self.results
        for root, dirs, files in sorted(os.walk(base)):
            if "sweep.toml" in files:
                points = read_points(root)
                rows.append([os.path.relpath(root, base), str(len(points)),
                             g(sum(p["core_hours"] for p in points), 2)])
        self.tables["studies"] = markdown_table(["study", "finished points", "core-hours"],
                                                rows) if rows else "(none)"

    def build(self):
        self.calibration()
        self.calibration("calibration/gap8", "calibration_gap8", primary=False)
        self.explicit()
        self.explicit_gap8()
        self.time_step()
        self.stiffness()
        self.substeps()
        # Each gap's studies, kept apart: the findings of each gap read its own (FINDINGS).
        for studies, method in ((self.SHEAR_RATE_STUDIES, self.shear_rate),
                                (self.VOLUME_FRACTION_STUDIES, self.volume_fraction),
                                (self.ROUGHNESS_STUDIES, self.roughness),
                                (self.RIGIDITY_STUDIES, self.rigidity),
                                (self.FRICTION_STUDIES, self.friction)):
            for key in studies:
                self.state[key] = method(key)
        self.seeds()
        self.box_size()
        self.mechanism()
        self.gap()
        self.box()
        self.found = self.findings()
        self.found_gap8 = self.findings("findings_gap8")
        self.studies_status()
        self.windows()

    def found_text(self, number):
        """The computed text of finding `number` (after build)."""
        return self.found[number]

    def fill(self, template):
        unknown = []

        def replace(match):
            key = match.group(1).strip()
            if key.startswith("table:"):
                name = key[len("table:"):]
                if name in self.tables:
                    return self.tables[name]
            elif key in self.values:
                return self.values[key]
            unknown.append(key)
            return match.group(0)

        text = re.sub(r"\{\{([^}]+)\}\}", replace, template)
        return text, unknown

    def draw(self):
        if shutil.which("gnuplot") is None:
            print("report: gnuplot not found: figures not drawn", file=sys.stderr)
            return
        os.makedirs(self.figures, exist_ok=True)
        for name, script in self.plots:
            path = os.path.join(self.figures, name)
            tmp = path + ".tmp.png"
            script = script.replace("set output '%s'" % name, "set output '%s'" % tmp)
            done = subprocess.run(["gnuplot"], input=script, text=True, capture_output=True)
            if done.returncode != 0:
                raise SystemExit("report: gnuplot failed on %s: %s" % (name, done.stderr))
            os.replace(tmp, path)


def main(argv):
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(here)
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--results", default=os.path.join(root, "results"))
    ap.add_argument("--template", default=os.path.join(root, "docs", "reproduction.in.md"))
    ap.add_argument("--out", default=os.path.join(root, "docs", "reproduction.md"))
    ap.add_argument("--figures", default=os.path.join(root, "docs", "figures"))
    ap.add_argument("--reference", default=os.path.join(root, "docs", "reference"))
    ap.add_argument("--fibershear", default=None,
                    help="the executable whose `fit` command fits the studies (default: "
                         "$FIBERSHEAR, build/release/fibershear, then PATH)")
    ap.add_argument("--check", action="store_true", help="write nothing; fail on an error")
    args = ap.parse_args(argv)
    report = Report(args.results, args.reference, args.figures,
                    args.fibershear or find_fibershear(root))
    report.build()
    with open(args.template) as f:
        text, unknown = report.fill(f.read())
    if unknown:
        print("report: unknown placeholders: " + ", ".join(sorted(set(unknown))),
              file=sys.stderr)
        return 1
    text = ("<!-- Generated by tools/report.py from results/ and %s: edit the template, "
            "then run tools/report.py. -->\n" % os.path.relpath(args.template, root)) + text
    if args.check:
        current = None
        if os.path.isfile(args.out):
            with open(args.out) as f:
                current = f.read()
        if current != text:
            print("report: %s is not what the results give: run tools/report.py" % args.out,
                  file=sys.stderr)
            return 1
        print("report: %d values, %d tables, %d figures: %s is up to date"
              % (len(report.values), len(report.tables), len(report.plots), args.out))
        return 0
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, args.out)
    report.draw()
    print("report: wrote %s (%d figures)" % (args.out, len(report.plots)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
