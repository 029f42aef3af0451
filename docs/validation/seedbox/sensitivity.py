#!/usr/bin/env python3
"""Seed-box sensitivities with common random numbers (docs/seedbox.md).

Usage: python3 docs/validation/seedbox/sensitivity.py docs/validation/seedbox

The folder holds one subfolder per parameter set (paper, uncalibrated,
mur_x2, mus_seed_0.3, mus_wall_0.559), each with the records sK.json of
random seeds K.

Pairs each perturbed run with the base run (paper.toml) of the same random
seed (the same seed sizes, orientations and insertion positions: only the
parameter differs), and reports per feature the mean paired change, its
standard error, the 95 % Student-t interval on n - 1 dof and the change per
unit of the parameter. Plain Python (no numpy) so it runs anywhere.
"""
import json, math, os, sys

# two-sided 95 % t quantiles, t(0.975, dof)
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228}

# name prefix -> (what changes, size of the change in its unit)
PERTURBATIONS = {
    "mur_x2": ("seed-seed rolling friction x 2 (all six pairs; + the paper value, 0.0032-0.047)", None),
    "mus_seed_0.3": ("seed-seed static friction 0.2 -> 0.3", 0.1),
    "mus_wall_0.559": ("seed-plexiglass static friction 0.459 -> 0.559", 0.1),
    "uncalibrated": ("uncalibrated.toml (all seed-seed rolling friction 0.01)", None),
}
FEATURES = ["L1_mm", "L2_mm", "surface_angle_deg"]


def load(folder):
    runs = {}
    for sub in sorted(os.listdir(folder)):
        d = os.path.join(folder, sub)
        if not os.path.isdir(d):
            continue
        for f in sorted(os.listdir(d)):
            if not (f.startswith("s") and f.endswith(".json") and f[1:-5].isdigit()):
                continue
            j = json.load(open(os.path.join(d, f)))
            if j.get("experiment") != "seedbox" or not j.get("complete") or not j.get("settled"):
                continue
            runs[(sub, int(f[1:-5]))] = j
    return runs


def main(folder):
    runs = load(folder)
    base = {s: j for (p, s), j in runs.items() if p == "paper"}
    print("| perturbation | feature | pairs | mean change | se | 95 % interval | per unit |")
    print("|---|---|---|---|---|---|---|")
    for prefix, (what, step) in PERTURBATIONS.items():
        pert = {s: j for (p, s), j in runs.items() if p == prefix}
        seeds = sorted(set(pert) & set(base))
        if len(seeds) < 2:
            continue
        for feat in FEATURES:
            d = [pert[s][feat] - base[s][feat] for s in seeds]
            n = len(d)
            m = sum(d) / n
            sd = math.sqrt(sum((x - m) ** 2 for x in d) / (n - 1))
            se = sd / math.sqrt(n)
            t = T975[n - 1]
            per = "" if step is None else "%+.1f per unit" % (m / step)
            print("| %s | %s | %d (seeds %s) | %+.2f | %.2f | [%+.2f, %+.2f] | %s |"
                  % (what, feat, n, ",".join(map(str, seeds)), m, se, m - t * se, m + t * se, per))
    print()
    print("| runs | feature | mean | sd between runs | n |")
    print("|---|---|---|---|---|")
    for prefix in ["paper"] + list(PERTURBATIONS):
        group = [j for (p, s), j in sorted(runs.items()) if p == prefix]
        if not group:
            continue
        for feat in FEATURES + ["wall_time_s"]:
            v = [j[feat] for j in group]
            m = sum(v) / len(v)
            sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else float("nan")
            print("| %s | %s | %.2f | %.2f | %d |" % (prefix, feat, m, sd, len(v)))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/validation/seedbox")
