#!/usr/bin/env python3
"""The table of a sweep's points, in Markdown, from the points' summary.json files.

    tools/study_table.py SWEEP_DIR [--base LABEL] [--columns eta_r,N1,...]
                         [--paper-power-law docs/reference/seed_power_law.csv]

For each finished point (SWEEP_DIR/point_NNN_*/summary.json): the settings that differ from the
base point (the first one, or --base: the point whose directory ends in _LABEL), the strain
reached and the averaging window, each quantity as mean +- standard error (block averaging),
marked with * where the drift test flags it, the wall-stress check (eta_r against the wall
stress minus the Reynolds stress, "ok" within two standard errors), and the point's cost in
hours of one core over all its attempts (a sweep point runs on one thread unless --threads
says otherwise). Points
that did not finish are listed with their status. With --paper-power-law, a column gives the
paper's eta_r at the point's phi and Gamma from its power-law fits eta_r = k Gamma^-m (the
file's rows by phi; only for points at the fits' fixed AR 16, eps_r 0.05, B~ 0.07, else "-").
Nothing in the table is typed by hand.
Standard library only.
"""
import argparse
import json
import math
import os
import re
import sys

DEFAULT_COLUMNS = ["eta_r", "eta_contact", "N1", "N2", "contacts_per_fiber", "mu_avg",
                   "max_overlap"]


def flatten(tree, prefix=""):
    out = {}
    for key, value in tree.items():
        name = prefix + key
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        else:
            out[name] = value
    return out


def short(value):
    if isinstance(value, float):
        return "%.4g" % value
    if isinstance(value, list):
        return "x".join(short(v) for v in value)
    return str(value)


def with_error(mean, err):
    """mean +- err with the error to two significant digits and the mean to match."""
    if mean is None:
        return "-"
    if err is None or err == 0 or not math.isfinite(err):
        return "%.4g" % mean
    digits = max(0, 1 - int(math.floor(math.log10(abs(err)))))
    return "%.*f +- %.*f" % (digits, mean, digits, err)


def run_seconds(point_dir, summary):
    """Wall seconds of every attempt of the point (a resumed run logs one "S s in all" per
    attempt in log.txt), else summary.json's wall_seconds."""
    total = 0.0
    try:
        with open(os.path.join(point_dir, "log.txt")) as f:
            for line in f:
                match = re.search(r"([0-9.]+) s in all", line)
                if match:
                    total += float(match.group(1))
    except OSError:
        pass
    return total if total > 0 else summary.get("wall_seconds", 0.0)


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep_dir")
    parser.add_argument("--base", help="label of the reference point (default: the first)")
    parser.add_argument("--columns", default=",".join(DEFAULT_COLUMNS))
    parser.add_argument("--threads", type=int, default=1, help="threads per point")
    parser.add_argument("--paper-power-law", help="the paper's power-law fits (CSV: phi,k,m)")
    args = parser.parse_args(argv)
    columns = [c for c in args.columns.split(",") if c]

    points = []
    for name in sorted(os.listdir(args.sweep_dir)):
        match = re.fullmatch(r"point_(\d+)(?:_(.*))?", name)
        path = os.path.join(args.sweep_dir, name, "summary.json")
        if not match or not os.path.isdir(os.path.join(args.sweep_dir, name)):
            continue
        label = match.group(2) or match.group(1)
        summary = None
        if os.path.isfile(path):
            with open(path) as f:
                try:
                    summary = json.load(f)
                except json.JSONDecodeError:
                    summary = None
        points.append((label, name, summary))
    if not points:
        sys.exit("error: no point_* directories in " + args.sweep_dir)

    base = None
    for label, _, summary in points:
        if summary is not None and (args.base is None or label == args.base):
            base = flatten(summary["parameters"])
            break
    if base is None:
        sys.exit("error: the base point " + (args.base or "(the first)") + " has no summary.json")

    paper = {}
    if args.paper_power_law:
        with open(args.paper_power_law) as f:
            rows = [line.strip() for line in f if line.strip() and not line.startswith("#")]
        header = rows[0].split(",")
        for row in rows[1:]:
            values = dict(zip(header, (float(v) for v in row.split(","))))
            paper[values["phi"]] = (values["k"], values["m"])

    def paper_eta(params):
        if not paper or params.get("fibers.aspect_ratio") != 16 or \
                abs(params.get("contact.roughness", 0) - 0.05) > 1e-12 or \
                abs(params.get("fibers.bending_rigidity", 0) - 0.07) > 1e-12:
            return "-"
        for phi, (k, m) in paper.items():
            if abs(params.get("fibers.volume_fraction", -1) - phi) < 1e-9:
                return "%.2f" % (k * params["contact.shear_rate"] ** -m)
        return "-"

    head = ["point", "changed", "strain (window)"] + columns + ["wall check", "core-h"]
    if paper:
        head.insert(3, "paper eta_r")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for label, directory, summary in points:
        if summary is None:
            print("| %s | not run yet |" % label + " |" * (len(head) - 2))
            continue
        params = flatten(summary["parameters"])
        changed = [k + " = " + short(v) for k, v in params.items()
                   if k in base and base[k] != v and not k.startswith("time.")]
        status = summary.get("status", "?")
        window = "%s (%s-%s)" % (short(summary.get("strain")),
                                 short(summary["averaging"]["from"]),
                                 short(summary.get("strain")))
        if status != "done":
            window += ", " + status
        cells = [label, "; ".join(changed) or "(base)", window]
        if paper:
            cells.append(paper_eta(params))
        averages = summary.get("averages", {})
        for column in columns:
            entry = averages.get(column)
            if not entry:
                cells.append("-")
                continue
            text = with_error(entry.get("mean"), entry.get("stderr"))
            if entry.get("drifting"):
                text += " *"
            cells.append(text)
        check = summary.get("wall_stress_check", {})
        try:
            diff = check["eta_r"]["mean"] - check["wall_minus_reynolds"]["mean"]
            err = math.hypot(check["eta_r"]["stderr"], check["wall_minus_reynolds"]["stderr"])
            cells.append(("ok" if abs(diff) <= 2 * err else "off") + " (%.2g +- %.2g)" % (diff, err))
        except (KeyError, TypeError):
            cells.append("-")
        cells.append("%.2f" % (run_seconds(os.path.join(args.sweep_dir, directory), summary) *
                               args.threads / 3600.0))
        print("| " + " | ".join(cells) + " |")
    print()
    print("`*`: the drift test flags the quantity over the averaging window (not steady).")


if __name__ == "__main__":
    main(sys.argv[1:])
