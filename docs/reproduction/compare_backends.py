#!/usr/bin/env python3
"""Compares two reproductions' final generations cell by cell (experiment x
setting): the kinematic run against the rapier2d run, as BENCHMARKS.md
quotes them.

    python3 docs/reproduction/compare_backends.py results/repro_kin results/repro_rap
"""
import re
import sys

ROW = re.compile(r"\| (O|OM|ODM|N|NM|NDM) \| (\d+) ± (\d+) \| ([\d.]+) ± ([\d.]+) \| ([\d.]+) ± ([\d.]+) \|")
TRIALS = 10


def final_generation(folder):
    """{(experiment, setting): (group performance, phototaxis mean, sd, largest cluster mean)}"""
    cells = {}
    for exp in ["exp1a", "exp1b", "exp2a", "exp2b"]:
        with open(f"{folder}/{exp}/report.md") as f:
            for line in f:
                m = ROW.match(line)
                if m:
                    cells[(exp, m[1])] = (float(m[2]), float(m[4]), float(m[5]), float(m[6]))
    return cells


def main():
    a, b = final_generation(sys.argv[1]), final_generation(sys.argv[2])
    photo = [abs(a[k][1] - b[k][1]) for k in a]
    cluster = [abs(a[k][3] - b[k][3]) for k in a]
    ratio = [b[k][0] / a[k][0] for k in a]
    # Difference of two means of TRIALS trials within two standard errors.
    within = sum(abs(a[k][1] - b[k][1]) <= 2 * ((a[k][2] ** 2 + b[k][2] ** 2) / TRIALS) ** 0.5 for k in a)
    worst = max(a, key=lambda k: abs(a[k][1] - b[k][1]))
    print(f"{len(a)} cells")
    print(f"phototaxis |difference|: mean {sum(photo) / len(photo):.3f}, largest {max(photo):.3f} ({worst[0]} {worst[1]})")
    print(f"phototaxis within two standard errors: {within} of {len(a)}")
    print(f"largest cluster |difference|: mean {sum(cluster) / len(cluster):.3f}, largest {max(cluster):.3f}")
    print(f"group performance, second / first: {min(ratio):.2f} to {max(ratio):.2f}")


if __name__ == "__main__":
    main()
