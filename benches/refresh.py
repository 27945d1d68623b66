#!/usr/bin/env python3
"""Re-measure a benchmark and rewrite its table in BENCHMARKS.md.

    benches/refresh.py MEASURE [MEASURE ...] [--runs N] [--bin DIR] [--dry-run]
    benches/refresh.py --list

Each measure's table sits in BENCHMARKS.md between `<!-- refresh:NAME -->`
and `<!-- /refresh:NAME -->`; the block is replaced by a line saying when,
where and how it was measured, then the new table. The binaries are those
of `--bin` (default target/release: build them first with `cargo build
--release --workspace`). Network measures run in a network namespace of
their own (`unshare -rn`, which the benches/ scripts use), so they need
user namespaces or root. Nothing else should run on the machine meanwhile.
"""

import argparse
import datetime
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "BENCHMARKS.md"


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    return f"{os.cpu_count()} cores of {cpu}, {mem:.0f} GiB"


def sh(cmd, **kw) -> str:
    """Runs a command, returns its stdout; a failure stops the script, showing stderr."""
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"refresh: {' '.join(map(str, cmd))} failed (exit {r.returncode}):\n{r.stderr[-4000:]}")
    return r.stdout + r.stderr


def timed(cmd) -> tuple[float, float]:
    """Wall seconds and maximum resident set (MB) of one run of `cmd`."""
    with tempfile.NamedTemporaryFile("r") as t:
        sh(["/usr/bin/time", "-o", t.name, "-f", "%e %M", *cmd])
        wall, rss_kb = t.read().split()[-2:]
    return float(wall), float(rss_kb) / 1024


def table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def sized_preset(work: Path, robots: int, side: float) -> Path:
    """presets/exp1a.yaml with another swarm size and arena side."""
    text = (ROOT / "presets/exp1a.yaml").read_text()
    text, n = re.subn(r"(?m)^(    count:) *\d+", rf"\g<1> {robots}", text)
    text, m = re.subn(r"(?m)^(    size_m:) *[\d.]+", rf"\g<1> {side}", text)
    if n != 1 or m != 1:
        sys.exit("refresh: could not size presets/exp1a.yaml")
    path = work / f"n{robots}.yaml"
    path.write_text(text)
    return path


def core(a):
    out = sh(["bash", "benches/core.sh", a.bin, a.bin, str(a.runs)])
    rates = {}
    for line in out.splitlines():
        f = line.split()
        if len(f) == 5 and f[1] == a.bin:
            rates.setdefault(f[0], []).append(float(f[4]))
    names = {"50": "50 robots", "clonal": "clonal generation 0", "500": "500 robots", "5000": "5000 robots"}
    rows = [(names[m], f"{statistics.median(r):.2f}") for m, r in rates.items()]
    return f"`benches/core.sh {a.bin} {a.bin} {a.runs}`, medians of {2 * a.runs} runs", table(
        ["measure", "M robot-ticks/s"], rows
    )


def instructions(a):
    out = sh(["bash", "benches/instructions.sh", a.bin])
    rows = [(f[0], f[1]) for f in (l.split() for l in out.splitlines()) if len(f) == 3 and f[0] == a.bin]
    return f"`benches/instructions.sh {a.bin}`", table(["binary", "instructions per robot-tick"], rows)


def evolve(a, work, *args):
    return [f"{a.bin}/kilobots", "evolve", *args, "-q", "--force", "--out", str(work / "out")]


def with_and_without_bag(a, run):
    """Runs `run(record)` for `--record final` and `--record none`, alternating,
    a.runs times each: (rows of median and range, median of the paired ratios)."""
    runs = {"final": [], "none": []}
    for _ in range(a.runs):
        for record in runs:
            runs[record].append(timed(run(record)))
    rows = []
    for record, label in [("final", "`--record final` (default)"), ("none", "`--record none`")]:
        walls = sorted(w for w, _ in runs[record])
        rows.append((label, f"{statistics.median(walls):.2f} s ({walls[0]:.2f} to {walls[-1]:.2f})",
                     f"{max(r for _, r in runs[record]):.0f} MB"))
    ratio = statistics.median(f[0] / n[0] for f, n in zip(runs["final"], runs["none"]))
    return rows, ratio


def main_job(a, work):
    rows, ratio = with_and_without_bag(a, lambda r: evolve(a, work, "exp1a", "--setting", "N", "--record", r))
    return f"`kilobots evolve exp1a --setting N --record R`, {a.runs} runs each, alternated, wall time", table(
        ["run", "wall time, median (range)", "max RSS"], rows
    ) + f"\n\nWith the bag / without, median of the paired runs: {ratio:.3f}."


def recording(a, work):
    big = sized_preset(work, 5000, 10.0)
    args = ["--setting", "N", "--trials", "1", "--generations", "2", "--ticks", "200", "--jobs", "1"]
    rows, ratio = with_and_without_bag(a, lambda r: evolve(a, work, str(big), *args, "--record", r))
    return f"5000 robots, 2 generations of 200 ticks, one job, `--record R`, {a.runs} runs each, alternated", table(
        ["run", "wall time, median (range)", "max RSS"], rows
    ) + f"\n\nWith the bag / without, median of the paired runs: {ratio:.3f}."


def clonal(a, work):
    runs = [
        ["exp1a-clonal", "--trials", "1", "--generations", "20"],
        ["exp1a", "--setting", "N", "--evaluation", "clonal", "--trials", "1", "--generations", "40"],
    ]
    rows = []
    for args in runs:
        walls = [timed(evolve(a, work, *args, "--jobs", "1", "--record", "none"))[0] for _ in range(a.runs)]
        rows.append((f"`kilobots evolve {' '.join(args)}`", f"{statistics.median(walls):.2f} s"))
    return f"one job, `--record none`, {a.runs} runs each, median wall time", table(["run", "wall time"], rows)


def reproduction(a, work):
    wall, rss = timed([f"{a.bin}/kilobots", "reproduce", "all", "--out", str(work / "repro"), "-q"])
    return "one run", table(["run", "wall time", "max RSS"], [("`kilobots reproduce all`", f"{wall:.1f} s", f"{rss:.0f} MB")])


def memory(a, work):
    big = sized_preset(work, 5000, 10.0)
    cells = {}
    for physics in ["kinematic", "rapier2d"]:
        for record in ["none", "final"]:
            cmd = evolve(a, work, str(big), "--setting", "N", "--trials", "1", "--generations", "2", "--ticks", "200",
                         "--jobs", "1", "--physics", physics, "--record", record)
            cells[physics, record] = max(timed(cmd)[1] for _ in range(2))
    fixed = [timed(evolve(a, work, str(big), "--setting", "N", "--trials", "1", "--generations", "1", "--ticks", "10",
                          "--jobs", "1", "--record", "none"))[0] for _ in range(a.runs)]
    rows = [(f"`{r}`", f"{cells['kinematic', r]:.1f} MB", f"{cells['rapier2d', r]:.1f} MB") for r in ["none", "final"]]
    return "`/usr/bin/time`, two runs each (memory), " + f"{a.runs} runs (fixed cost)", table(
        ["record", "kinematic", "rapier2d"], rows
    ) + f"\n\nFixed cost (one generation of 10 ticks, wall time, median): {statistics.median(fixed):.2f} s."


def test_output(test):
    return sh(["cargo", "test", "--release", "-p", "kilobot_evolve", "--test", test, "--", "--nocapture"])


def allocation(a):
    out = test_output("no_allocation_per_tick")
    m = re.search(r"allocations per 1000 ticks: kinematic (\d+), rapier2d (\d+)", out)
    if not m:
        sys.exit("refresh: the allocation test printed no counts")
    return "`cargo test --release -p kilobot_evolve --test no_allocation_per_tick -- --nocapture`", table(
        ["backend", "heap allocations per 1000 ticks of a running evaluation"],
        [("kinematic", m[1]), ("rapier2d", m[2])],
    )


def backends(a):
    out = test_output("backends_agree")
    rows = []
    for m in re.finditer(r"(\S+): rapier2d \(phototaxis, largest cluster\) = \(([\d.]+), ([\d.]+)\), kinematic = \(([\d.]+), ([\d.]+)\)", out):
        rows.append((m[1], *(f"{float(x):.3f}" for x in (m[2], m[4], m[3], m[5]))))
    if not rows:
        sys.exit("refresh: the backends test printed no shares")
    return "`cargo test --release -p kilobot_evolve --test backends_agree -- --nocapture`", table(
        ["LUTs", "rapier2d phototaxis", "kinematic phototaxis", "rapier2d largest cluster", "kinematic largest cluster"], rows
    )


MEDIANS = re.compile(r"^(\S+) (\d+) robots,? (?:new: |([\w-]+): )?medians T(\d+) [\d.]+ s, T(\d+) [\d.]+ s: (\d+) lockstep ticks/s(?:, (\d+) datagrams a tick)?")


def lockstep(a):
    out = sh(["bash", "benches/lockstep.sh", a.bin, a.bin, str(a.runs)])
    rows = {}
    for line in out.splitlines():
        m = MEDIANS.match(line)
        # Both columns are the same binary: the second one's medians.
        if m and m[3] != "old":
            rows[m[1], m[2], m[4], m[5]] = (int(m[6]), m[7])
    body = [(f"{p}, {r} ({t1}/{t2})", *v) for (p, r, t1, t2), v in rows.items()]
    return f"`benches/lockstep.sh {a.bin} {a.bin} {a.runs}`", table(["path, robots (T1/T2)", "lockstep ticks/s", "datagrams a tick"], body)


def against_plain(a, mode, label, base="plain"):
    """benches/lockstep_modes.sh, `base` (plain DDS) against `mode`: a table of both and their ratio."""
    out = sh(["bash", "benches/lockstep_modes.sh", str(a.runs), base, mode])
    rates = {}
    for line in out.splitlines():
        m = MEDIANS.match(line)
        if m:
            rates[(m[1], m[2], m[4], m[5]), m[3]] = int(m[6])
    keys = sorted({k for k, _ in rates}, key=lambda k: (k[0] != "swarm", int(k[1])))
    body = []
    for k in keys:
        plain, other = rates.get((k, base)), rates.get((k, mode))
        ratio = f"{other / plain:.2f}" if plain and other else "-"
        body.append((f"{k[0]}, {k[1]} ({k[2]}/{k[3]})", plain or "failed", other or "failed", ratio))
    header = ["path, robots (T1/T2)", "plain, lockstep ticks/s", label, f"{label} / plain"]
    return f"`benches/lockstep_modes.sh {a.runs} {base} {mode}`", table(header, body)


def secure(a):
    return against_plain(a, "secure", "secured")


def zenoh(a):
    return against_plain(a, "zenoh", "Zenoh")


def zenoh_apart(a):
    return against_plain(a, "zenoh-apart", "Zenoh", base="plain-apart")


def workers(a, work):
    base = ["exp1a", "--setting", "N", "--trials", "4", "--generations", "5", "--record", "none"]
    rows = []
    for n in [1, 2, 4]:
        cmd = " ".join(evolve(a, work, *base, "--transport", "ros2", "--simulators", str(n)))
        walls = [timed(["unshare", "-rn", "sh", "-c", f"ip link set lo up && {cmd}"])[0] for _ in range(a.runs)]
        rows.append((str(n), 20 / statistics.median(walls)))
    walls = [timed(evolve(a, work, *base, "--jobs", "2"))[0] for _ in range(a.runs)]
    rows.append(("embedded (`--jobs 2`)", 20 / statistics.median(walls)))
    one = rows[0][1]
    return f"20 evaluations, {a.runs} runs each, medians", table(
        ["workers", "evaluations/s", "vs 1 worker"], [(w, f"{e:.2f}", f"{e / one:.2f}") for w, e in rows]
    )


def solver(a, work):
    rows = []
    for iters in [1, 2, 4]:
        out = sh(["cargo", "run", "--release", "-q", "-p", "kilobot_evolve", "--example", "overlap_probe", "--", "50", str(iters)])
        m = re.search(r"worst pair overlap ([\d.]+) mm", out)
        if not m:
            sys.exit("refresh: overlap_probe printed no overlap")
        text = (ROOT / "presets/exp1a.yaml").read_text()
        text, n = re.subn(r"(?m)^(    solver_iterations:) *\d+", rf"\g<1> {iters}", text)
        if n != 1:
            sys.exit("refresh: presets/exp1a.yaml has no solver_iterations")
        cfg = work / f"iters{iters}.yaml"
        cfg.write_text(text)
        cmd = evolve(a, work, str(cfg), "--setting", "N", "--trials", "1", "--generations", "30", "--jobs", "1",
                     "--physics", "rapier2d", "--record", "none")
        wall = statistics.median(timed(cmd)[0] for _ in range(a.runs))
        rows.append((str(iters), f"{float(m[1]):.2f} mm", f"{30 * 5000 * 50 / wall / 1e6:.2f}"))
    return f"`overlap_probe -- 50 N` and 30 generations of exp1a N on rapier2d, one job, {a.runs} runs each", table(
        ["solver iterations", "worst overlap", "M robot-ticks/s (wall, start-up included)"], rows
    )


def checkpoints(a, work):
    walls = {"default": [], "every1000": []}
    for _ in range(a.runs):
        for name, extra in [("default", []), ("every1000", ["--checkpoint-every", "1000"])]:
            walls[name].append(timed(evolve(a, work, "exp1a", "--setting", "N", "--record", "none", *extra))[0])
    d, e = statistics.median(walls["default"]), statistics.median(walls["every1000"])
    rows = [("synced every generation (default)", f"{d:.2f} s"), ("`--checkpoint-every 1000`", f"{e:.2f} s"),
            ("cost of the default", f"{100 * (d / e - 1):.1f}%, {1000 * (d - e) / 1500:.2f} ms per fsync (1500 of them)")]
    return f"`kilobots evolve exp1a --setting N --record none`, {a.runs} rounds alternated, medians", table(
        ["checkpoints", "wall time"], rows
    )


def foxglove(a, work):
    """The main job's own time ("done in": the evolution and its results)
    alone, with one client that reads every message without decoding it
    (benches/foxglove_drain.py: the server's cost), and with one that
    decodes every message (Foxglove's client library under Node.js,
    tests/foxglove_watch.mjs: the server's and the viewer's, on the same
    cores); each run started once its client subscribes (--foxglove-wait)
    and stopped (SIGINT) once its results are written, before the stream
    plays out; alternated."""
    if not (ROOT / "tests/node_modules/@foxglove/ws-protocol").is_dir():
        sys.exit("refresh: foxglove needs node with Foxglove's client library: npm ci --prefix tests")
    done = re.compile(r"done in ([0-9.]+) s")
    clients = {
        "alone": None,
        "drain": lambda url: [sys.executable, str(ROOT / "benches/foxglove_drain.py"), url],
        "decoding": lambda url: ["node", str(ROOT / "tests/foxglove_watch.mjs"), url, str(work / "seen.jsonl"),
                                 "--count-only"],
    }

    def run(kind):
        cmd = [f"{a.bin}/kilobots", "evolve", "exp1a", "--setting", "N", "--force", "--out", str(work / "out")]
        if clients[kind]:
            cmd += ["--foxglove", "127.0.0.1:0", "--foxglove-wait"]
        p = subprocess.Popen(cmd, cwd=ROOT, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
        client = None
        secs = None
        for line in p.stderr:
            if clients[kind] and client is None and "ws://" in line:
                url = line[line.index("ws://"):].split()[0]
                client = subprocess.Popen(clients[kind](url), cwd=ROOT / "tests", stdout=subprocess.DEVNULL)
            m = done.search(line)
            if m:
                secs = float(m.group(1))
                if clients[kind]:
                    p.send_signal(2)
        p.wait()
        if client is not None:
            client.wait()
        if secs is None:
            sys.exit(f"refresh: foxglove: a run ({kind}) printed no 'done in' line")
        return secs

    runs = {kind: [] for kind in clients}
    for _ in range(a.runs):
        for kind in clients:
            runs[kind].append(run(kind))
    labels = {"alone": "alone", "drain": "one client reading every message (foxglove_drain.py)",
              "decoding": "one client decoding every message (foxglove_watch.mjs)"}
    rows = []
    for kind, t in runs.items():
        t = sorted(t)
        ratio = "" if kind == "alone" else f"{statistics.median(w / u for w, u in zip(runs[kind], runs['alone'])):.3f}"
        rows.append((labels[kind], f"{statistics.median(t):.2f} s ({t[0]:.2f} to {t[-1]:.2f})", ratio))
    return (f"`kilobots evolve exp1a --setting N [--foxglove 127.0.0.1:0 --foxglove-wait]` and its client, "
            f"{a.runs} runs each, alternated, the run's own time (its \"done in\" line)"), table(
        ["run", "time, median (range)", "over alone, median of the paired runs"], rows
    )


MEASURES = {
    "core": (core, False),
    "instructions": (instructions, False),
    "main": (main_job, True),
    "recording": (recording, True),
    "clonal": (clonal, True),
    "reproduction": (reproduction, True),
    "memory": (memory, True),
    "allocation": (allocation, False),
    "backends": (backends, False),
    "lockstep": (lockstep, False),
    "secure": (secure, False),
    "zenoh": (zenoh, False),
    "zenoh-apart": (zenoh_apart, False),
    "workers": (workers, True),
    "solver": (solver, True),
    "checkpoints": (checkpoints, True),
    "foxglove": (foxglove, True),
}


def rewrite(name: str, how: str, body: str, dry: bool):
    text = DOC.read_text()
    start, end = f"<!-- refresh:{name} -->", f"<!-- /refresh:{name} -->"
    if text.count(start) != 1 or text.count(end) != 1:
        sys.exit(f"refresh: BENCHMARKS.md has no single block {start} ... {end}")
    head, rest = text.split(start)
    _, tail = rest.split(end)
    date = datetime.date.today().isoformat()
    block = f"{start}\nMeasured {date} on {machine()} with {how}.\n\n{body}\n{end}"
    if dry:
        print(block)
    else:
        DOC.write_text(head + block + tail)
        print(f"refresh: BENCHMARKS.md, {name}: rewritten")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("measures", nargs="*", metavar="MEASURE")
    p.add_argument("--runs", type=int, default=3, help="runs of each binary or command (default 3)")
    p.add_argument("--bin", default="target/release", help="folder of the kilobots binaries (default target/release)")
    p.add_argument("--dry-run", action="store_true", help="print the new blocks instead of writing them")
    p.add_argument("--list", action="store_true", help="name the measures")
    a = p.parse_args()
    if a.list:
        print(" ".join(MEASURES))
        return
    if not a.measures:
        p.error("name at least one measure (--list names them)")
    unknown = [m for m in a.measures if m not in MEASURES]
    if unknown:
        p.error(f"unknown measure {', '.join(unknown)}; the measures: {' '.join(MEASURES)}")
    if a.runs < 1:
        p.error("--runs must be at least 1")
    if not (ROOT / a.bin / "kilobots").exists():
        p.error(f"--bin: no kilobots binary in {a.bin}; build it with cargo build --release --workspace")
    for name in a.measures:
        fn, needs_work = MEASURES[name]
        if needs_work:
            with tempfile.TemporaryDirectory() as work:
                how, body = fn(a, Path(work))
        else:
            how, body = fn(a)
        rewrite(name, how, body, a.dry_run)


if __name__ == "__main__":
    if shutil.which("bash") is None:
        sys.exit("refresh: needs bash")
    main()
