#!/usr/bin/env python3
"""Does exp2b's evolved swarm follow the light, or the path it was evolved on?

The preset exp2b-evolved (CMA-ES, clonal evaluation scored over the last
fifth, NDM, 3 trials x 300 generations, seed 1; evolved with the light moving
from the bottom-right corner to the top-left one) is evolved unless its
folder holds a finished run (the run is committed, compressed, to
docs/evolvability/exp2b-paths/evolved), then each trial's fittest individual is put on
all 50 robots and evaluated with `kilobots evaluate` on 5 fresh placements
(trial seed 77) with the light moving along four paths: the one it evolved
on, the same diagonal reversed, and the other diagonal both ways. Beside it
the same LUTs with the light sensor blinded (setting BDM): what the swarm
does without the light. Three shares of robots within 0.2 m of the light:
at the end, averaged over the evaluation and over its last half (every
100th tick), means over the 3 trials.

With --held-out it takes instead the 10 trials of held-out seed 11
(docs/evolvability/evolved-exp2b-seed11, which run_held_out.sh evolves and
commits), adds each mean's 95% bootstrap interval and tests the evolved
LUTs against the same LUTs blinded, trial by trial (Wilcoxon signed-rank,
exact, two-sided; p Holm-corrected over the 12 tests of paths x measures).

    python3 docs/evolvability/exp2b_paths.py             # about 30 min on 2 cores, most of it the evolution
    python3 docs/evolvability/exp2b_paths.py --held-out  # about 2 min

writes docs/evolvability/exp2b-paths/shares.csv and README.md (with
--held-out, docs/evolvability/exp2b-paths-seed11/).
"""

import csv
import os
import subprocess
import sys
import tempfile

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
KILOBOTS = os.environ.get("KILOBOTS", os.path.join(ROOT, "target", "release", "kilobots"))
RUN = os.path.join(ROOT, "results", "exp2b-paths", "evolved")
OUT = os.path.join(ROOT, "docs", "evolvability", "exp2b-paths")
DATA = os.path.join(OUT, "evolved")  # the run as committed: config, report, figures, populations (zstd)
PRESET = os.path.join(ROOT, "presets", "exp2b-evolved.yaml")
EVOLVED_FROM, EVOLVED_TO = "[0.45, -0.45]", "[-0.45, 0.45]"
PATHS = [
    ("as evolved: bottom right to top left", EVOLVED_FROM, EVOLVED_TO),
    ("reversed: top left to bottom right", EVOLVED_TO, EVOLVED_FROM),
    ("other diagonal: bottom left to top right", "[-0.45, -0.45]", "[0.45, 0.45]"),
    ("other diagonal reversed: top right to bottom left", "[0.45, 0.45]", "[-0.45, -0.45]"),
]
TRIALS = 3
EVALUATIONS = 5
SEED = 77
HELD_OUT = os.path.join(ROOT, "docs", "evolvability", "evolved-exp2b-seed11")
HELD_OUT_OUT = os.path.join(ROOT, "docs", "evolvability", "exp2b-paths-seed11")
HELD_OUT_TRIALS = 10
MEASURES = ("at the end", "over the evaluation", "over its last half")


def evolve():
    """Evolves the preset into RUN (or goes on with it) unless DATA holds it, then commits it to DATA."""
    if os.path.isdir(os.path.join(DATA, "populations")):
        return
    if os.path.exists(os.path.join(RUN, "report.md")):
        commit()
        return
    if os.path.isdir(os.path.join(RUN, "checkpoints")):
        cmd = [KILOBOTS, "evolve", "--resume", RUN, "--jobs", "2", "-q"]
    else:
        cmd = [KILOBOTS, "evolve", "exp2b-evolved", "--jobs", "2", "-q", "--record", "none", "--out", RUN]
    subprocess.run(cmd, cwd=ROOT, check=True)
    commit()


def commit():
    os.makedirs(os.path.join(DATA, "populations"), exist_ok=True)
    subprocess.run(["cp", "-r"] + [os.path.join(RUN, f) for f in ("config.yaml", "report.md", "figures")] + [DATA],
                   check=True)
    subprocess.run(["zstd", "-q", "-19", "-f", os.path.join(RUN, "generations.csv"), "-o",
                    os.path.join(DATA, "generations.csv.zst")], check=True)
    for name in sorted(os.listdir(os.path.join(RUN, "populations"))):
        subprocess.run(["zstd", "-q", "-19", "-f", os.path.join(RUN, "populations", name), "-o",
                        os.path.join(DATA, "populations", name + ".zst")], check=True)


def config(start, end):
    """The preset with the light's path replaced, as a temporary file."""
    text = open(PRESET).read()
    for key, value in (("from:", start), ("to:", end)):
        lines = [l for l in text.splitlines() if l.strip().startswith(key)]
        assert len(lines) == 1, f"the preset has one '{key}' line"
        head = lines[0][: lines[0].index(key) + len(key)]
        text = text.replace(lines[0], f"{head} {value}")
    f = tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False)
    f.write(text)
    f.close()
    return f.name


def shares(cfg, setting, population):
    cmd = [KILOBOTS, "evaluate", cfg, "--setting", setting, "--lut", population, "--best",
           "--evaluations", str(EVALUATIONS), "--seed", str(SEED)]
    last = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout.strip().splitlines()[-1]
    # "mean phototaxis fraction over 5 evaluations: E (over time: T, over the last half: H)"
    end = float(last.split(":")[1].split("(")[0])
    over_time = float(last.split("over time:")[1].split(",")[0])
    half = float(last.split("over the last half:")[1].rstrip(")"))
    return end, over_time, half


def main():
    held_out = sys.argv[1:] == ["--held-out"]
    if sys.argv[1:] not in ([], ["--held-out"]):
        sys.exit("usage: exp2b_paths.py [--held-out]")
    data, out, trials = (HELD_OUT, HELD_OUT_OUT, HELD_OUT_TRIALS) if held_out else (DATA, OUT, TRIALS)
    if held_out and not os.path.isdir(os.path.join(data, "populations")):
        sys.exit(f"{data} has no populations: run `bash docs/evolvability/run_held_out.sh exp2b` first")
    if not held_out:
        evolve()
    os.makedirs(out, exist_ok=True)
    rows = []
    for name, start, end in PATHS:
        cfg = config(start, end)
        try:
            for t in range(trials):
                pop = os.path.join(data, "populations", f"NDM_trial{t:02}.json.zst")
                for setting, label in (("NDM", "evolved"), ("BDM", "the same LUTs blinded")):
                    rows.append((name, label, t) + shares(cfg, setting, pop))
        finally:
            os.unlink(cfg)
    with open(os.path.join(out, "shares.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["path", "swarm", "trial", "at_end", "over_time", "over_last_half"])
        w.writerows(rows)
    md = held_out_table(rows, trials) if held_out else table(rows, trials)
    with open(os.path.join(out, "README.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    print("\n".join(md))


def table(rows, trials):
    md = [
        "# exp2b: the evolved swarm on paths it was not evolved on",
        "",
        "Generated by `python3 docs/evolvability/exp2b_paths.py` (its docstring says what it runs); every value",
        "is in [shares.csv](shares.csv). Share of robots within 0.2 m of the moving light, mean over the",
        f"{trials} trials of {EVALUATIONS} placements each (each trial's fittest individual on all robots).",
        "",
        "| light's path | swarm | at the end | over the evaluation | over its last half |",
        "|---|---|---|---|---|",
    ]
    for name, _, _ in PATHS:
        for label in ("evolved", "the same LUTs blinded"):
            v = [r for r in rows if r[0] == name and r[1] == label]
            means = [sum(r[k] for r in v) / len(v) for k in (3, 4, 5)]
            md.append(f"| {name} | {label} | {means[0]:.3f} | {means[1]:.3f} | {means[2]:.3f} |")
    return md


def held_out_table(rows, trials):
    import numpy as np
    from scipy import stats

    from noise_robustness import bootstrap, holm

    md = [
        "# exp2b on held-out seed 11: the evolved swarm on paths it was not evolved on",
        "",
        "Generated by `python3 docs/evolvability/exp2b_paths.py --held-out` (its docstring says what it runs)",
        "from the committed final populations of [evolved-exp2b-seed11](../evolved-exp2b-seed11/report.md);",
        "every value is in [shares.csv](shares.csv). Share of robots within 0.2 m of the moving light, mean",
        f"over the {trials} trials of {EVALUATIONS} placements each (each trial's fittest individual on all",
        "robots) with its 95% bootstrap interval; evolved against the same LUTs blinded, paired by trial",
        "(Wilcoxon signed-rank, exact, two-sided; p Holm-corrected over the 12 tests of the table).",
        "",
        "| light's path | measure | evolved | the same LUTs blinded | difference | p | p (Holm) |",
        "|---|---|---|---|---|---|---|",
    ]
    lines = []
    for name, _, _ in PATHS:
        for k, measure in zip((3, 4, 5), MEASURES):
            seen = {label: [r[k] for r in sorted(rows, key=lambda r: r[2]) if r[0] == name and r[1] == label]
                    for label in ("evolved", "the same LUTs blinded")}
            a, b = seen["evolved"], seen["the same LUTs blinded"]
            p = 1.0 if np.all(np.subtract(a, b) == 0) else stats.wilcoxon(a, b).pvalue
            lines.append((name, measure, a, b, p))
    adjusted = holm(np.array([line[4] for line in lines]))
    for (name, measure, a, b, p), q in zip(lines, adjusted):
        ea, eb = bootstrap(a), bootstrap(b)
        md.append(f"| {name} | {measure} | {ea[0]:.3f} [{ea[1]:.3f}, {ea[2]:.3f}] | {eb[0]:.3f} [{eb[1]:.3f}, "
                  f"{eb[2]:.3f}] | {ea[0] - eb[0]:+.3f} | {p:.4f} | {q:.4f} |")
    return md

if __name__ == "__main__":
    sys.exit(main())
