"""Landing on the edge of oscillation from z0 = 5, 10, ..., 50 m: the full table.

Runs ``scenarios/paper/variants/edge_landing_safeguards.toml`` (ideal observer) for every start
height with a chosen landing method and prints, per run, the stop reason and
final height, and over all runs the fits ``z = a K + b`` of the (K, z) pairs of
the landing phase where ``|e_cov| < epsilon``: below 15 m, above 15 m, and all.
``tests/test_edge_landing.py`` checks the same rules on a subset of heights.

Usage::

    python docs/edge_landing_grid.py                      # the paper's law
    python docs/edge_landing_grid.py --feedforward        # with the feed-forward of the descent
    python docs/edge_landing_grid.py --method exponential # exponential-gain landing
"""

from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pyco import scenario as sc  # noqa: E402

SCENARIO = ROOT / "scenarios" / "paper" / "variants" / "edge_landing_safeguards.toml"
HEIGHTS = tuple(float(z) for z in range(5, 55, 5))
SPLIT = 15.0  # m


def landing_pairs(result, epsilon):
    """(K, z) of the landing phase where |e_cov| < epsilon."""
    keep = (result["phase"] == 1.0) & (np.abs(result["cov_error"]) < epsilon)
    return np.asarray(result["gain"])[keep], np.asarray(result["z"])[keep]


def run_one(z0, overrides=()):
    scn = sc.load(SCENARIO, [f"plant.parameters.z0={z0}", *overrides])
    res = sc.run(scn)
    k, z = landing_pairs(res, scn.supervisor.epsilon)
    return {"z0": z0, "stop": res.stop_reason, "final_z": float(res["z"][-1]), "K": k, "z": z}


def fit(k, z):
    if len(k) < 2:
        return (float("nan"), float("nan"))
    a, b = np.polyfit(k, z, 1)
    return (float(a), float(b))


def fits(runs):
    """Slopes below and above ``SPLIT`` and the whole fit, from a list of :func:`run_one` records."""
    K = np.concatenate([r["K"] for r in runs]) if runs else np.zeros(0)
    Z = np.concatenate([r["z"] for r in runs]) if runs else np.zeros(0)
    lo, hi = Z < SPLIT, Z >= SPLIT
    return {
        "below": fit(K[lo], Z[lo]),
        "above": fit(K[hi], Z[hi]),
        "all": fit(K, Z),
        "n": (int(lo.sum()), int(hi.sum())),
    }


def overrides_for(feedforward=False, method="adaptive"):
    return [f"adaptive.feedforward={'true' if feedforward else 'false'}", f'supervisor.landing_method="{method}"']


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--feedforward", action="store_true")
    ap.add_argument("--method", default="adaptive", choices=("adaptive", "exponential"))
    ap.add_argument("--heights", type=float, nargs="*", default=HEIGHTS)
    ap.add_argument("--set", action="append", default=[], help="extra scenario override")
    args = ap.parse_args(argv)
    ov = overrides_for(args.feedforward, args.method) + args.set
    with ProcessPoolExecutor(max_workers=os.cpu_count() or 1) as ex:
        runs = list(ex.map(run_one, args.heights, [ov] * len(args.heights)))
    for r in runs:
        print(f"z0 = {r['z0']:5.1f} m  stop = {r['stop']:14s} final z = {r['final_z']:7.3f} m  pairs = {len(r['K'])}")
    f = fits(runs)
    (a1, b1), (a2, b2), (a, b) = f["below"], f["above"], f["all"]
    print(f"below {SPLIT:g} m: z = {a1:.4f} K {b1:+.3f}  (n = {f['n'][0]})")
    print(f"above {SPLIT:g} m: z = {a2:.4f} K {b2:+.3f}  (n = {f['n'][1]})")
    print(f"all:          z = {a:.4f} K {b:+.3f}")
    print(f"slope ratio above/below = {a2 / a1:.3f}")


if __name__ == "__main__":
    main()
