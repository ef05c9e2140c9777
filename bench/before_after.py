#!/usr/bin/env python3
"""Summarises a bench/before_after.sh run: WORK/{base,current}/<rep>/ hold each rep's
throughput_vs_hand.csv, shadows.json and outputs.json. Writes OUT_DIR/before_after.json
and OUT_DIR/before_after.md: per measure, the median over the reps of each rep's own
median, the spread (min - max of those), and current / base.

    python3 bench/before_after.py WORK [OUT_DIR]
"""
import csv
import json
import platform
import os
import statistics
import sys
from pathlib import Path

work = Path(sys.argv[1])
out = Path(sys.argv[2]) if len(sys.argv) > 2 else Path(__file__).resolve().parent / "results"


def reps(side):
    d = work / side
    return sorted((p for p in d.iterdir() if p.is_dir()), key=lambda p: int(p.name)) if d.is_dir() else []


def throughput(d):
    f = d / "throughput_vs_hand.csv"
    if not f.exists():
        return {}
    rows = [r for r in csv.DictReader(l for l in f.open() if not l.startswith("#"))]
    m = {}
    for r in rows:
        if r["section"] != "vs_hand" or float(r["shininess"]) != 32:
            continue
        n = int(r["lights"])
        m["kernel ms, precise, %d light%s" % (n, "" if n == 1 else "s")] = float(r["precise_ms_median"])
        m["kernel CPU ms, precise, %d light%s" % (n, "" if n == 1 else "s")] = float(r["precise_cpu_ms_median"])
    return m


def json_rows(d, name):
    """The rows of a benchmark's results file, none where it was not run."""
    f = d / name
    return json.loads(f.read_text())["rows"] if f.exists() else []


def shadows(d):
    m = {}
    for r in json_rows(d, "shadows.json"):
        if r["mode"] != "unshadowed":
            name = "exact" if r["mode"] == "exact" else "fast, stride %d" % r["stride"]
            m["shadow build ms, %s" % name] = r["build_ms"]["median"]
    return m


def outputs(d):
    m = {}
    for r in json_rows(d, "outputs.json"):
        if "batch_fps" in r:
            m["batch / I/O floor, %s" % r["output"]] = r["ratio"]
            m["batch frames/s, %s" % r["output"]] = r["batch_fps"]["median"]
    return m


def measures(d):
    m = {}
    for f in (throughput, shadows, outputs):
        m.update(f(d))
    return m


sides = {s: [measures(d) for d in reps(s)] for s in ("base", "current")}
names = []
for s in sides.values():
    for m in s:
        names += [k for k in m if k not in names]
higher_better = lambda k: k.startswith("batch")  # noqa: E731
# run.txt (before_after.sh): "base=PATH (commit)", "current=PATH (commit)",
# "reps=N start=DATE load=L" and "end=DATE load=L", a line each.
run = (work / "run.txt").read_text() if (work / "run.txt").exists() else ""
info = {}
for line in run.splitlines():
    key, _, value = line.partition("=")
    if key in ("base", "current"):
        info[key] = value
    else:
        words = dict(w.split("=", 1) for w in line.split() if "=" in w)
        prefix = "end_" if "end" in words else ""
        info.update({(prefix + k if k == "load" else k): v for k, v in words.items()})
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")),
           platform.processor())
rows = []
for k in names:
    b = [m[k] for m in sides["base"] if k in m]
    c = [m[k] for m in sides["current"] if k in m]
    if not b or not c:
        continue
    mb, mc = statistics.median(b), statistics.median(c)
    rows.append({"measure": k, "base": {"median": mb, "min": min(b), "max": max(b), "n": len(b)},
                 "current": {"median": mc, "min": min(c), "max": max(c), "n": len(c)},
                 "current_over_base": mc / mb if mb else None, "higher_is_better": higher_better(k)})

out.mkdir(parents=True, exist_ok=True)
device = ""
for d in reps("current"):
    if (d / "shadows.json").exists():
        device = json.loads((d / "shadows.json").read_text()).get("device", "").split(" / ")[-1]
        break
j = {"bench": "before_after", "base": info.get("base", "?"), "current": info.get("current", "?"),
     "reps": len(sides["base"]), "start": info.get("start", "?"), "end": info.get("end", "?"),
     "cpu": "%s, %d CPUs" % (cpu, os.cpu_count()), "rows": rows}
(out / "before_after.json").write_text(json.dumps(j, indent=1) + "\n")
# The machine and date of the run, for bench/performance_tables.py (stamps.json, as run_all.sh writes it).
stamps_path = out / "stamps.json"
stamps = json.loads(stamps_path.read_text()) if stamps_path.exists() else {}
pocl = device.split("-")[0:-1] if "-" in device else []
stamps["before_after.md"] = {
    "date": j["start"], "how": "run", "load": info.get("end_load", "?"),
    "machine": j["cpu"] + (", PoCL device `%s`" % "-".join(pocl) if pocl else "")}
stamps_path.write_text(json.dumps(stamps, indent=1, sort_keys=True) + "\n")


def commit_of(side):
    """'PATH (commit)' as run.txt gives it: the commit, else the path."""
    return side.rsplit("(", 1)[-1].rstrip(")") if "(" in side else side


def f(v):
    return "%.3g" % v if abs(v) < 10 else "%.1f" % v


md = ["# Before / after, in one run", "",
      "Base: %s; current: %s. %d reps, alternated (base, current, current, base, ...) so that "
      "other load falls on both alike; each cell: the median over the reps of each rep's median "
      "(spread: min - max over the reps). Run %s to %s; load average at the start %s, at the end %s."
      % (commit_of(j["base"]), commit_of(j["current"]), j["reps"], j["start"][:16].replace("T", " "),
         j["end"][:16].replace("T", " "), info.get("load", "?"), info.get("end_load", "?")),
      "",
      "| measure | base median (spread) | current median (spread) | current / base |",
      "|---|---|---|---|"]
for r in rows:
    b, c = r["base"], r["current"]
    better = "higher is better" if r["higher_is_better"] else "lower is better"
    reps_note = "" if b["n"] == j["reps"] else ", %d reps" % b["n"]
    md.append("| %s (%s%s) | %s (%s - %s) | %s (%s - %s) | %.3f |"
              % (r["measure"], better, reps_note, f(b["median"]), f(b["min"]), f(b["max"]), f(c["median"]),
                 f(c["min"]), f(c["max"]), r["current_over_base"] or 0))
(out / "before_after.md").write_text("\n".join(md) + "\n")
print("\n".join(md))
