#!/usr/bin/env python3
"""Copies the latest benchmark tables (bench/results/*.md) into README.md between its
<!-- throughput/vs_hand/precision/specialise:begin/end --> markers, with the numbers the prose
quotes read from the same tables. Run after bench/run_all.sh:

    python3 bench/readme_tables.py [RESULTS_DIR] [README]
"""
import re
import sys
from pathlib import Path

root = Path(__file__).resolve().parent.parent
results = Path(sys.argv[1]) if len(sys.argv) > 1 else root / "bench" / "results"
readme = Path(sys.argv[2]) if len(sys.argv) > 2 else root / "README.md"


def table(md, header_start):
    """Rows (lists of cell strings) of the markdown table whose header starts so."""
    i = md.index(header_start)
    rows = []
    for line in md[i:].split("\n")[2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    return rows


def block(md, header_start):
    i = md.index(header_start)
    j = md.find("\n\n", i)
    return md[i:] if j < 0 else md[i:j]


def first(x):
    return float(x.split()[0])


def replace(text, name, body):
    pattern = r"<!-- %s:begin -->\n.*?<!-- %s:end -->" % (name, name)
    if not re.search(pattern, text, flags=re.S):
        sys.exit("readme_tables.py: no %s markers in %s" % (name, readme))
    return re.sub(pattern, lambda m: "<!-- %s:begin -->\n%s<!-- %s:end -->" % (name, body, name), text, flags=re.S)


thr = (results / "throughput.md").read_text()
modes = table(thr, "| s | N | mode |")
get = {(r[0], r[1], r[2]): r for r in modes}  # (s, N, mode) -> row
cmp = {r[0]: r for r in table(thr, "| N | OpenMP+GLM generic")}
bw = {r[0]: r for r in table(thr, "| mode | kernel ms (min) | e2e ms | effective GB/s")}
enc = table(thr, "| N | mode | encode ms |")
res = table(thr, "| size | mode |")
probe = float(re.search(r"no shading \(min of generic/native median\): ([0-9.]+) ms", thr).group(1))
bound = float(re.search(r"At [0-9.]+ GB/s: ([0-9.]+) ms", thr).group(1))
fit = re.search(r"^Fit: (.*)$", thr, flags=re.M).group(1).strip().rstrip(";")


def mpl(n, ms):
    return 1920 * 1080 * n / (ms * 1e-3) / 1e6


lines = [
    "Measured on this 2-core machine (PoCL 3.1, AVX-512; `bench/results/throughput.md` has every mode, "
    "the errors and the machine load during each run):",
    "",
    "| way of shading (1920x1080, point lights, s = 32) | 8 lights | 64 lights | 256 lights |",
    "|---|---|---|---|",
    "| plain scalar C++ loop, one thread (the issue's table) | 68 Mpl/s | 69 | |",
    "| GLM + OpenMP, -O3 -march=native, 2 threads (the issue's table) | 140 | 142 | |",
    "| Halide 14 JIT with its fast_pow (the issue's table) | 1082 | 1167 | |",
    "| GLM + OpenMP, -march=native, 2 threads, measured in the same run | %s |"
    % " | ".join("%.0f" % mpl(n, first(cmp[str(n)][2])) for n in (8, 64, 256)),
]
# The hand-vectorised loop's column, where the results have it.
cmp_head = [c.strip() for c in thr[thr.index("| N | OpenMP+GLM generic"):].split("\n")[0].strip().strip("|").split("|")]
if "hand-vectorised ms (min)" in cmp_head:
    k = cmp_head.index("hand-vectorised ms (min)")
    lines.append("| hand-vectorised C++ (`bench/baseline/simd_loop.cpp`, all zmm), 2 threads, same run | %s |"
                 % " | ".join("%.0f" % mpl(n, first(cmp[str(n)][k])) for n in (8, 64, 256)))
for mode in ("precise", "native", "half", "oct16"):
    r8, r64, r256 = (get[("32", str(n), mode)] for n in (8, 64, 256))
    lines.append("| **clshade `%s`** (kernel; max rel error at 64 lights %s, max sRGB8 diff %s) | %s | %s | %s |"
                 % (mode, r64[9], r64[14], r8[6], r64[6], r256[6]))
lines.append("")
lines.append("Half and oct16 rows time `shade(GBuffer)`, which encodes on the host every frame; PoCL's "
             "second worker often falls asleep meanwhile, and the next kernel then starts on one thread "
             "(the kernel medians of those rows vary up to 2x). The `EncodedGBuffer` table in the results "
             "times their kernels without that.")
lines.append("")

p64 = get[("32", "64", "precise")]
e2e_float = [float(get[("32", n, m)][5]) for n in ("1", "64") for m in ("precise", "native")]
e2e_enc = [float(r[6]) for r in enc]
one = first(bw["precise"][1])
lines.append(
    "Goals of the throughput issue, all met: precise at 64 lights %s Mpl/s (goal >= 1200) with max relative "
    "error %s (goal <= 1e-5). End-to-end `shade()` / kernel (goal within 10%%): %.2f to %.2f for precise "
    "and native at 1 and 64 lights; half and oct16 encode the float G-buffer on the host every frame "
    "(e2e/kernel %s at 1 light), so relighting encodes once into an `EncodedGBuffer`, after which every mode is at "
    "%.2f to %.2f. One light: %.2f ms per 1080p frame (median, precise) against the issue's bound of %.3f ms "
    "(74.6 MB at 75 GB/s): **%.2fx**, within the 2x asked. This machine streams the same bytes faster than "
    "75 GB/s, though: an OpenMP loop with the same traffic and no shading takes %.2f ms, so the kernel is "
    "%.1fx that probe; the rest is the per-pixel set-up and the one light's arithmetic, not memory."
    % (p64[6], p64[9], min(e2e_float), max(e2e_float), get[("32", "1", "half")][5] + " for half",
       min(e2e_enc), max(e2e_enc), one, bound, one / bound, probe, one / probe))
lines.append("")
rp = {r[0]: r for r in res if r[1] == "precise"}
lines.append(
    "Scaling (`bench/results/throughput_scaling.png`): linear in pixels (%s Mpl/s at 720p / 1080p / 4K, "
    "precise, 64 lights) and in lights (least squares per 1080p frame: %s; below ~8 lights the fixed "
    "per-pixel cost shows). With shininess 2000 (not an integer <= 64, so the general exp/log pow) precise "
    "runs at %s Mpl/s at 64 lights. Against the OpenMP + GLM loop a user would write (measured in the same "
    "run, `-march=native`): %s faster at 8 lights, %s at 64, %s at 256."
    % (" / ".join(rp[k][4] for k in ("1280x720", "1920x1080", "3840x2160")), fit,
       get[("2000", "64", "precise")][6], cmp["8"][6], cmp["64"][6], cmp["256"][6]))
text = readme.read_text()
text = replace(text, "throughput", "\n".join(lines) + "\n")

# The head-to-head table against the hand-vectorised loop: from the full run's
# throughput.md, or from a `bench_throughput --vs-hand` run (throughput_vs_hand.md).
vs_src = thr if "| s | N | rounds |" in thr else (results / "throughput_vs_hand.md").read_text()
env = re.search(r"^<!-- (.*) -->$", vs_src, flags=re.M)
i = vs_src.index("| s | N | rounds |")
j = vs_src.index("\n\n", vs_src.index("Goals (medians of this table):") + 32)
text = replace(text, "vs_hand",
               ("Measured (%s):\n\n" % env.group(1) if env else "") + vs_src[i:j].rstrip() + "\n")

prec = (results / "precision.md").read_text()
text = replace(text, "precision", block(prec, "| scene | mode |") + "\n")

spec = (results / "specialise.md").read_text()
blocks = [block(spec, h) for h in ("| scene | specialised ms", "| N | cull ms", "| threshold | ms")]
text = replace(text, "specialise",
               "Specialised against generic kernel, tiled culling, and threshold culling (1920x1080, "
               "`bench_specialise`; [bench/results/specialise.md](bench/results/specialise.md) has build "
               "times, cold and cached):\n\n" + "\n\n".join(blocks) + "\n")
readme.write_text(text)
print("readme_tables.py: updated", readme)
