#!/usr/bin/env python3
"""Writes the benchmark tables of bench/results/ into docs/performance.md, between its
<!-- NAME:begin --> / <!-- NAME:end --> markers (the prose around them is kept), each
table stamped with the machine (CPU, PoCL device, kernel layout) and the date of its run.
Run after bench/run_all.sh:

    python3 bench/performance_tables.py [RESULTS_DIR] [PERFORMANCE_MD]

The date comes from RESULTS_DIR/stamps.json (written by run_all.sh) where it has the
file, else from the file's last commit (git), else from its modification time. A table
older than the last change to the code it measures (CHANGED) is marked as such.
"""
import datetime
import json
import re
import subprocess
import sys
from pathlib import Path

root = Path(__file__).resolve().parent.parent
results = Path(sys.argv[1]) if len(sys.argv) > 1 else root / "bench" / "results"
target = Path(sys.argv[2]) if len(sys.argv) > 2 else root / "docs" / "performance.md"

# The last change to the code each results file measures: a table taken before it
# times older code. (date, what changed, the results files it concerns.)
CHANGED = [
    # The beauty kernel: PIXVEC 3, the material folded into the light records, then the
    # vfpclassps range test and ordinary image stores.
    ("2026-12-15T13:01:00+00:00", "the kernel of %s (PIXVEC 3, the material folded into the light records, "
     "ordinary image stores): its times are an older kernel's",
     {"throughput.md", "precision.md", "specialise.md", "coverage.md", "python.md"}),
    # bench_outputs' batch rows: clshade::Batch itself instead of the bench's copy of the
    # CLI's pipeline (the same steps).
    ("2026-12-22T09:46:26+00:00", "bench_outputs timed clshade::Batch (%s): its batch rows time the "
     "benchmark's own copy of the same pipeline", {"outputs.md"}),
]

stamps = {}
if (results / "stamps.json").exists():
    stamps = json.loads((results / "stamps.json").read_text())


def git_date(path):
    """The committer date of the file's last commit, if the file is committed unchanged."""
    try:
        rel = str(path.resolve().relative_to(root))
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--", rel],
                               capture_output=True, text=True, check=True).stdout.strip()
        if dirty:
            return None
        out = subprocess.run(["git", "-C", str(root), "log", "-1", "--format=%cI", "--", rel],
                             capture_output=True, text=True, check=True).stdout.strip()
        return out or None
    except (subprocess.CalledProcessError, ValueError, OSError):
        return None


def env_line(text):
    """The results file's environment line (`<!-- device: ... -->` or `device: ...`)."""
    m = re.search(r"^(?:<!-- )?(device: .*?)(?: -->)?$", text, flags=re.M)
    return m.group(1) if m else ""


def machine(env, path):
    """'CPU (PoCL device, N CU; kernel layout)' from an environment line."""
    name = path.name
    if name == "shadows.md" and not env and (results / "shadows.json").exists():
        dev = json.loads((results / "shadows.json").read_text()).get("device", "")
        env = "device: " + dev.split(" / ")[-1] + " (" + dev.split(" / ")[0] + ")"
    if stamps.get(name, {}).get("machine"):
        return stamps[name]["machine"]
    m = re.match(r"device: (\S+?)-([A-Z][^(]*?) \((.*?)\)(?: \||$)", env)
    if not m:
        return "machine not recorded"
    pocl_dev, cpu, inside = m.groups()
    parts = [p.strip() for p in inside.split(", ")]
    cu = next((p.split()[0] for p in parts if re.fullmatch(r"\d+ CU", p)), None)
    version = next((p.replace("OpenCL 3.0 PoCL HSTR: ", "") for p in parts[1:] if not re.fullmatch(r"\d+ CU", p)), None)
    s = "%s, %s device `%s`" % (stamps.get(name, {}).get("cpu", cpu),
                                "PoCL" if "Portable" in parts[0] else parts[0], pocl_dev)
    if version:
        s += " (%s)" % version
    if cu:
        s += ", %s compute units" % cu
    layout = [k + " " + v for k, v in re.findall(r"#define (PIXVEC|TILE_W) (\d+)", env)]
    if layout:
        s += "; kernel %s" % ", ".join(layout)
    return s


def date_of(path):
    st = stamps.get(path.name, {})
    if st.get("date"):
        return st["date"], st.get("how", "run")
    g = git_date(path)
    if g:
        return g, "committed"
    t = datetime.datetime.fromtimestamp(path.stat().st_mtime, datetime.timezone.utc)
    return t.isoformat(timespec="seconds"), "file written"


def stamp(path):
    text = path.read_text()
    date, how = date_of(path)
    day = date[:16].replace("T", " ") + " UTC"
    s = "*Machine: %s. Date: %s (%s). Source: [bench/results/%s](../bench/results/%s).*" % (
        machine(env_line(text), path), day, how, path.name, path.name)
    load = stamps.get(path.name, {}).get("load")
    if load:
        s = s[:-1] + " Load average as it finished: %s.*" % load
    for when, what, files in CHANGED:
        if path.name in files and date < when:
            s += "\n\n*Taken before %s; rerun to refresh.*" % (what % (when[:16].replace("T", " ") + " UTC"))
    return s


def body(path):
    """The results file as markdown for docs/: no environment line, its own headings as
    bold lines, its images linked from docs/."""
    out = []
    for line in path.read_text().split("\n"):
        if re.match(r"^(<!-- )?device: ", line):
            continue
        m = re.match(r"^#+ (.*)$", line)
        if m:
            line = "**%s**" % m.group(1)
        line = re.sub(r"\]\(([a-z_]+\.png)\)", r"](../bench/results/\1)", line)
        out.append(line)
    return re.sub(r"\n{3,}", "\n\n", "\n".join(out)).strip() + "\n"


def replace(text, name, content):
    pattern = r"<!-- %s:begin -->\n.*?<!-- %s:end -->" % (name, name)
    if not re.search(pattern, text, flags=re.S):
        sys.exit("performance_tables.py: no %s markers in %s" % (name, target))
    return re.sub(pattern, lambda m: "<!-- %s:begin -->\n%s<!-- %s:end -->" % (name, content, name), text,
                  flags=re.S)


def table(md, header_start):
    """Rows (lists of cell strings) of the markdown table whose header starts so."""
    i = md.index(header_start)
    rows = []
    for line in md[i:].split("\n")[2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    return rows


def first(x):
    return float(x.split()[0])


def mpl(n, ms):
    return 1920 * 1080 * n / (ms * 1e-3) / 1e6


text = target.read_text()

# --- Throughput: the headline table and the goals, computed from throughput.md -------
thr_path = results / "throughput.md"
thr = thr_path.read_text()
modes = table(thr, "| s | N | mode |")
get = {(r[0], r[1], r[2]): r for r in modes}  # (s, N, mode) -> row
cmp = {r[0]: r for r in table(thr, "| N | OpenMP+GLM generic")}
bw = {r[0]: r for r in table(thr, "| mode | kernel ms (min) | e2e ms | effective GB/s")}
enc = table(thr, "| N | mode | encode ms |")
res = table(thr, "| size | mode |")
probe = float(re.search(r"no shading \(min of generic/native median\): ([0-9.]+) ms", thr).group(1))
bound = float(re.search(r"At [0-9.]+ GB/s: ([0-9.]+) ms", thr).group(1))
fit = re.search(r"^Fit: (.*)$", thr, flags=re.M).group(1).strip().rstrip(";")

lines = [stamp(thr_path), "",
         "| way of shading (1920x1080, point lights, s = 32) | 8 lights | 64 lights | 256 lights |",
         "|---|---|---|---|",
         "| plain scalar C++ loop, one thread (the throughput issue's table) | 68 Mpl/s | 69 | |",
         "| GLM + OpenMP, -O3 -march=native, 2 threads (the issue's table) | 140 | 142 | |",
         "| Halide 14 JIT with its fast_pow (the issue's table) | 1082 | 1167 | |",
         "| GLM + OpenMP, -march=native, 2 threads, measured in the same run | %s |"
         % " | ".join("%.0f" % mpl(n, first(cmp[str(n)][2])) for n in (8, 64, 256))]
cmp_head = [c.strip() for c in thr[thr.index("| N | OpenMP+GLM generic"):].split("\n")[0].strip().strip("|").split("|")]
if "hand-vectorised ms (min)" in cmp_head:
    k = cmp_head.index("hand-vectorised ms (min)")
    lines.append("| hand-vectorised C++ (`bench/baseline/simd_loop.cpp`), 2 threads, same run | %s |"
                 % " | ".join("%.0f" % mpl(n, first(cmp[str(n)][k])) for n in (8, 64, 256)))
for mode in ("precise", "native", "half", "oct16"):
    r8, r64, r256 = (get[("32", str(n), mode)] for n in (8, 64, 256))
    lines.append("| **clshade `%s`** (kernel; max rel error at 64 lights %s, max sRGB8 diff %s) | %s | %s | %s |"
                 % (mode, r64[9], r64[14], r8[6], r64[6], r256[6]))
lines += ["", "Half and oct16 rows time `shade(GBuffer)`, which encodes on the host every frame; the "
          "`EncodedGBuffer` table in the results file times their kernels without that.", ""]
p64 = get[("32", "64", "precise")]
e2e_float = [float(get[("32", n, m)][5]) for n in ("1", "64") for m in ("precise", "native")]
e2e_enc = [float(r[6]) for r in enc]
one = first(bw["precise"][1])
lines.append(
    "Precise at 64 lights: %s Mpl/s with max relative error %s. End-to-end `shade()` / kernel: %.2f to "
    "%.2f for precise and native at 1 and 64 lights; half and oct16 from a float G-buffer encode it "
    "every frame (e2e/kernel %s at 1 light), so relighting encodes once into an `EncodedGBuffer`, after "
    "which every mode is at %.2f to %.2f. One light: %.2f ms per 1080p frame (median, precise) against "
    "the memory bound of %.3f ms (74.6 MB at 75 GB/s): %.2fx; an OpenMP loop with the same traffic and "
    "no shading takes %.2f ms here, so the kernel is %.1fx that probe: the rest is the per-pixel set-up "
    "and the light's arithmetic, not memory."
    % (p64[6], p64[9], min(e2e_float), max(e2e_float), get[("32", "1", "half")][5] + " for half",
       min(e2e_enc), max(e2e_enc), one, bound, one / bound, probe, one / probe))
lines.append("")
rp = {r[0]: r for r in res if r[1] == "precise"}
lines.append(
    "Scaling ([throughput_scaling.png](../bench/results/throughput_scaling.png)): linear in pixels (%s "
    "Mpl/s at 720p / 1080p / 4K, precise, 64 lights) and in lights (least squares per 1080p frame: %s). "
    "With shininess 2000 (the general exp/log pow) precise runs at %s Mpl/s at 64 lights. Against the "
    "OpenMP + GLM loop (same run, `-march=native`): %s faster at 8 lights, %s at 64, %s at 256."
    % (" / ".join(rp[k][4] for k in ("1280x720", "1920x1080", "3840x2160")), fit,
       get[("2000", "64", "precise")][6], cmp["8"][6], cmp["64"][6], cmp["256"][6]))
text = replace(text, "throughput", "\n".join(lines) + "\n")

# --- Against the hand loop: from the full run's throughput.md, or a --vs-hand run ----
vs_path = thr_path if "| s | N | rounds |" in thr else results / "throughput_vs_hand.md"
vs_src = vs_path.read_text()
i = vs_src.index("| s | N | rounds |")
j = vs_src.index("\n\n", vs_src.index("Goals (medians of this table):") + 32)
text = replace(text, "vs_hand", stamp(vs_path) + "\n\n" + vs_src[i:j].rstrip() + "\n")

# --- Whole results files ----------------------------------------------------------------
for name, fname in (("precision", "precision.md"), ("stability", "stability.md"), ("specialise", "specialise.md"),
                    ("shadows", "shadows.md"), ("outputs", "outputs.md"), ("coverage", "coverage.md"),
                    ("python", "python.md"), ("shots", "shots.md"), ("tiers_cold", "tiers_cold.md"),
                    ("tiers_warm", "tiers_warm.md"), ("penumbra", "penumbra.md"),
                    ("before_after", "before_after.md")):
    path = results / fname
    if not path.exists():
        text = replace(text, name, "*Not measured yet: %s is missing.*\n" % fname)
        continue
    content = body(path)
    if name == "precision":
        content = content.replace("\n![error vs run time](../bench/results/precision.png)\n", "\n")
    text = replace(text, name, stamp(path) + "\n\n" + content)
target.write_text(text)
print("performance_tables.py: updated", target)
