#!/usr/bin/python3
"""Checks `geoposed bench --estimate EST --reference REF` against evo's own code.

A developer's tool, not a test: evo is not packaged in Debian. It imports evo's core
modules (evo/core: sync, trajectory, metrics; numpy + scipy, Debian python3-scipy) from
an evo source checkout given with --evo, computes what `evo_ape tum REF EST [-a [-s]]`
(translation part and rotation angle in degrees) and `evo_rpe tum REF EST --delta D
--delta_unit m [-a [-s]]` report, and compares every statistic with geoposed's JSON.

  tools/bench/evo_crosscheck.py --evo EVO_CHECKOUT --geoposed build/daemon/geoposed \\
      EST.tum REF.tum [--align none|se3|sim3] [--delta 1,10] [--t-max-diff 0.01]

Prints one line per figure (evo, geoposed, relative difference); exit status 0 when all
agree to 1e-6 relative (1e-9 absolute near zero), 1 when one does not.
"""
import argparse
import copy
import json
import subprocess
import sys

STATS = ["rmse", "mean", "median", "std", "min", "max", "sse"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("estimate")
    ap.add_argument("reference")
    ap.add_argument("--evo", required=True, help="an evo source checkout (holding evo/core)")
    ap.add_argument("--geoposed", default="geoposed")
    ap.add_argument("--align", default="none", choices=["none", "se3", "sim3"])
    ap.add_argument("--delta", default="1", help="RPE deltas in metres, comma separated")
    ap.add_argument("--t-max-diff", type=float, default=0.01)
    a = ap.parse_args()
    sys.path.insert(0, a.evo)
    import numpy as np
    from evo.core import metrics, sync
    from evo.core.trajectory import PoseTrajectory3D
    from evo import __version__ as evo_version

    def load(path):  # as evo.tools.file_interface.read_tum_trajectory_file
        m = np.loadtxt(path, comments="#", ndmin=2)
        return PoseTrajectory3D(m[:, 1:4], np.roll(m[:, 4:], 1, axis=1), m[:, 0])

    deltas = [float(d) for d in a.delta.split(",")]
    ours = json.loads(subprocess.run(
        [a.geoposed, "bench", "--estimate", a.estimate, "--reference", a.reference, "--align",
         a.align, "--rpe-distances", a.delta, "--max-diff", repr(a.t_max_diff), "--format",
         "json"], check=True, capture_output=True, text=True).stdout)

    ref, est = sync.associate_trajectories(load(a.reference), load(a.estimate), a.t_max_diff)
    if a.align != "none":
        est.align(ref, correct_scale=a.align == "sim3")
    rows = []

    def compare(name, evo_metric, our_block, unit):
        stats = evo_metric.get_all_statistics()
        for s in STATS:
            key = f"{s}_{unit}2" if s == "sse" else f"{s}_{unit}"
            rows.append((f"{name}.{s}", float(stats[s]), our_block[key]))

    for relation, block, unit in ((metrics.PoseRelation.translation_part, "ate", "m"),
                                  (metrics.PoseRelation.rotation_angle_deg, "rotation", "deg")):
        m = metrics.APE(relation)
        m.process_data((ref, est))
        compare(f"ape.{block}", m, ours[block], unit)
    for k, d in enumerate(deltas):
        for relation, block, unit in ((metrics.PoseRelation.translation_part, "translation", "m"),
                                      (metrics.PoseRelation.rotation_angle_deg, "rotation", "deg")):
            m = metrics.RPE(relation, d, metrics.Unit.meters, all_pairs=False)
            m.process_data((copy.deepcopy(ref), copy.deepcopy(est)))
            rows.append((f"rpe.{d:g}m.pairs", float(len(m.error)), float(ours["rpe"][k]["pairs"])))
            compare(f"rpe.{d:g}m.{block}", m, ours["rpe"][k][block], unit)
    rows.insert(0, ("matched", float(ref.num_poses), float(ours["matched"])))

    bad = 0
    print(f"evo {evo_version} vs geoposed, align {a.align}")
    for name, e, g in rows:
        diff = abs(e - g) / max(abs(e), 1e-300) if abs(e) > 1e-9 else abs(e - g)
        ok = diff <= 1e-6 if abs(e) > 1e-9 else abs(e - g) <= 1e-9
        bad += not ok
        print(f"{name:<28} {e:>18.12g} {g:>18.12g} {diff:>10.2e} {'' if ok else 'DIFFERS'}")
    print("all agree" if not bad else f"{bad} differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
