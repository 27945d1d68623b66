#!/usr/bin/env python3
"""Prints the "What evolves" table of docs/reproduction/README.md from a
reproduction folder (default results/repro): for every experiment and
setting, the mean behaviour share over all trials of the first 10 and of
the last 10 generations, and the ratio of their mean group performances.
Then the table its claims table cites for the paper's statement on ODM's
motors in Exp 1a (left plateau by generation 50, right by 100): ODM's mean
left and right motor speeds over all trials in generations 0-9, 45-54,
95-104 and the last 10.

    python3 docs/reproduction/tables.py results/repro
    python3 docs/reproduction/tables.py docs/reproduction     # from the committed data
"""
import csv
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

SETTINGS = ["O", "OM", "ODM", "N", "NM", "NDM"]
ROWS = [
    ("exp1a", "exp1a, within 0.2 m of the light"),
    ("exp1b", "exp1b, farther than 0.4 m"),
    ("exp2a", "exp2a, within 0.2 m of the light on"),
    ("exp2b", "exp2b, within 0.2 m of the moving light"),
]


def rows(folder):
    """The rows of folder's generations.csv, or of generations.csv.zst (as
    docs/reproduction commits them), through the zstd command."""
    plain = folder / "generations.csv"
    if plain.exists():
        return plain.read_text().splitlines()
    packed = subprocess.run(["zstd", "-dc", str(folder / "generations.csv.zst")], check=True,
                            capture_output=True, text=True)
    return packed.stdout.splitlines()


def load(folder):
    """{setting: {generation: [(phototaxis, group performance, left, right) per trial]}}"""
    data = defaultdict(lambda: defaultdict(list))
    for row in csv.DictReader(rows(folder)):
        data[row["setting"]][int(row["generation"])].append(
            (float(row["phototaxis_fraction"]), float(row["group_performance"]), float(row["mean_left"]),
             float(row["mean_right"]))
        )
    return data


def window_mean(gens, which, column):
    values = [t[column] for g in which for t in gens[g]]
    return sum(values) / len(values)


def main():
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "results/repro")
    print("| experiment | " + " | ".join(SETTINGS) + " |")
    print("|---" * (len(SETTINGS) + 1) + "|")
    ratios = {}
    for exp, label in ROWS:
        data = load(root / exp)
        cells = []
        for s in SETTINGS:
            gens = data[s]
            last = max(gens)
            first10, last10 = range(0, 10), range(last - 9, last + 1)
            cells.append(f"{window_mean(gens, first10, 0):.2f} -> {window_mean(gens, last10, 0):.2f}")
            ratios[(exp, s)] = window_mean(gens, last10, 1) / window_mean(gens, first10, 1)
        print(f"| {label} | " + " | ".join(cells) + " |")
    cells = [", ".join(f"{e[3:] if i else e} {ratios[(e, s)]:.2f}" for i, (e, _) in enumerate(ROWS)) for s in SETTINGS]
    print("| group performance, last 10 / first 10 | " + " | ".join(cells) + " |")
    gens = load(root / "exp1a")["ODM"]
    last = max(gens)
    windows = [range(0, 10), range(45, 55), range(95, 105), range(last - 9, last + 1)]
    print()
    print("| exp1a, ODM, mean over trials | generations 0-9 | 45-54 | 95-104 | last 10 |")
    print("|---|---|---|---|---|")
    for column, motor in ((2, "left motor"), (3, "right motor")):
        print(f"| {motor} | " + " | ".join(f"{window_mean(gens, w, column):.3f}" for w in windows) + " |")


if __name__ == "__main__":
    main()
