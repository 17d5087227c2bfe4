#!/usr/bin/env python3
"""Accuracy of the fusion on sessions with the defects of real devices (issue 11).

For each seed, a copy of a built-in scenario's YAML is made with the simulator's existing
knobs set from the seed (deterministically): a raw magnetometer (hard iron 5-50 uT per
axis with a random sign, soft-iron scale 0-10 % per axis), an accelerometer bias of 0-0.15
m/s^2 in a random direction, and a GNSS vertical error 1.5-3x the horizontal. It is then
simulated (`geoposed simulate --no-camera`), replayed (`geoposed replay --no-slam`, with
`--config` when given) and evaluated (`geoposed bench SESSION OUT`), and the figures of
each seed and their means are printed as a Markdown table (and JSON with --json).

    fusion/bench/robust_sessions.py --geoposed build/daemon/geoposed \
        --scenario square-walk --seeds 21-40 [--profile raw|calibrated] [--no-mag]
        [--calibrate] [--work /tmp/robust] [--json FILE]

`--profile calibrated` keeps the scenario's own sensors (the simulator's defaults) and
only sets the bias and vertical error. `--no-mag` replays with the magnetometer disabled
(`fusion: {magnetometer: {enabled: false}}`). Tuning seeds 1-20, held-out seeds 21-40.
"""

import argparse
import json
import math
import os
import random
import re
import subprocess
import sys


def seeds_of(text):
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out.extend(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return out


def defects(seed, profile):
    """The defects of the device of `seed` (a generator independent of the simulator's)."""
    rng = random.Random(1000003 * seed + 17)
    d = {}
    if profile == "raw":
        d["hard_iron_uT"] = [rng.choice([-1, 1]) * rng.uniform(5.0, 50.0) for _ in range(3)]
        d["soft_iron_diag"] = [1.0 + rng.uniform(-0.10, 0.10) for _ in range(3)]
    u = [rng.gauss(0, 1) for _ in range(3)]
    n = math.sqrt(sum(x * x for x in u))
    mag = rng.uniform(0.0, 0.15)
    d["accel_bias"] = [mag * x / n for x in u]
    d["vertical_ratio"] = rng.uniform(1.5, 3.0)
    return d


def fmt_list(v):
    return "[" + ", ".join(f"{x:.4f}" for x in v) + "]"


def scenario_copy(base_yaml, d):
    lines = base_yaml.splitlines()
    out = []
    gm_h, white_h = 1.5, 0.6  # the consumer receiver's defaults (gnss_model.hpp)
    err = (f"error: {{gm_v_m: {gm_h * d['vertical_ratio']:.3f}, "
           f"white_v_m: {white_h * d['vertical_ratio']:.3f}}}")
    for line in lines:
        if line.startswith("imu0:"):
            line = f"imu0: {{update_rate: 200, initial_accel_bias: {fmt_list(d['accel_bias'])}}}"
        elif line.startswith("mag0:") and "hard_iron_uT" in d:
            s = d["soft_iron_diag"]
            soft = [s[0], 0, 0, 0, s[1], 0, 0, 0, s[2]]
            line = (f"mag0: {{rate_hz: 50, hard_iron_uT: {fmt_list(d['hard_iron_uT'])}, "
                    f"soft_iron: {fmt_list(soft)}}}")
        elif line.startswith("gnss0:"):
            if line.rstrip().endswith("}"):
                line = line.rstrip()[:-1] + ", " + err + "}"
            else:
                out.append(line)
                line = "  " + err
        out.append(line)
    return "\n".join(out) + "\n"


def builtin_yaml(exe, name):
    # The built-in scenarios are the YAML files in tools/simulate/scenarios/.
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.join(here, "..", "..", "tools", "simulate", "scenarios", name + ".yaml")
    with open(path) as f:
        return f.read()


def run(cmd, log):
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    log.write(" ".join(cmd) + "\n" + r.stdout)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}")
    return r.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--geoposed", default="build/daemon/geoposed")
    ap.add_argument("--scenario", default="square-walk")
    ap.add_argument("--seeds", default="21-40")
    ap.add_argument("--profile", choices=["raw", "calibrated"], default="raw")
    ap.add_argument("--no-mag", action="store_true")
    ap.add_argument("--calibrate", action="store_true",
                    help="replay with fusion: {magnetometer: {calibrate: true}}")
    ap.add_argument("--work", default="/tmp/robust-sessions")
    ap.add_argument("--json")
    a = ap.parse_args()
    exe = os.path.abspath(a.geoposed)
    os.makedirs(a.work, exist_ok=True)
    base = builtin_yaml(exe, a.scenario)
    config = None
    if a.no_mag or a.calibrate:
        config = os.path.join(a.work, "no-mag.yaml" if a.no_mag else "calibrate.yaml")
        with open(config, "w") as f:
            f.write("fusion: {magnetometer: {%s}}\n" %
                    ("enabled: false" if a.no_mag else "calibrate: true"))
    rows = []
    for seed in seeds_of(a.seeds):
        d = defects(seed, a.profile)
        tag = f"{a.scenario}-{a.profile}-{seed}"
        yml = os.path.join(a.work, tag + ".yaml")
        with open(yml, "w") as f:
            f.write(scenario_copy(base, d))
        ses = os.path.join(a.work, tag)
        out = os.path.join(ses, "out-nomag" if a.no_mag else ("out-cal" if a.calibrate else "out"))
        with open(os.path.join(a.work, tag + ".log"), "w") as log:
            if not os.path.exists(os.path.join(ses, "session.yaml")):
                run([exe, "simulate", "--out", ses, "--scenario", yml, "--seed", str(seed),
                     "--no-camera"], log)
            cmd = [exe, "replay", ses, "--out", out, "--no-slam", "--pose-rate", "10"]
            if config:
                cmd += ["--config", config]
            run(cmd, log)
            rep = json.loads(run([exe, "bench", ses, out, "--format", "json"], log))
        with open(os.path.join(out, "summary.json")) as f:
            summ = json.load(f)
        t = rep["trajectories"]
        f_, g_ = t["filter"], t["gnss"]
        nees = rep["nees"]
        cnt = summ.get("filter_counters", {})
        rows.append({
            "seed": seed,
            "hard_iron_uT": d.get("hard_iron_uT"),
            "accel_bias": d["accel_bias"],
            "filter_ate": f_["ate"]["position_m"]["rmse"],
            "gnss_ate": g_["ate"]["position_m"]["rmse"],
            "filter_v": f_["ate"]["vertical_m"]["rmse"],
            "gnss_v": g_["ate"]["vertical_m"]["rmse"],
            "tilt": f_["rotation_deg"]["tilt"]["rmse"],
            "yaw": f_["rotation_deg"]["yaw"]["rmse"],
            "nees_full": (nees.get("full") or {}).get("mean"),
            "nees_pos": (nees.get("position") or {}).get("mean"),
            "coverage": nees.get("position_coverage95"),
            "rows": f_["rows"],
            "init": summ.get("filter_init_method"),
            "yaw_resets": cnt.get("yaw_resets"),
        })
        r = rows[-1]
        print(f"seed {seed}: ATE {r['filter_ate']:.2f} / GNSS {r['gnss_ate']:.2f}, "
              f"vert {r['filter_v']:.2f} / {r['gnss_v']:.2f}, tilt {r['tilt']:.2f}, "
              f"yaw {r['yaw']:.2f}, NEES15 {r['nees_full']}, cov {r['coverage']}, "
              f"init {r['init']}, resets {r['yaw_resets']}", file=sys.stderr)

    def mean(k):
        v = [r[k] for r in rows if r[k] is not None]
        return sum(v) / len(v) if v else float("nan")

    ratios = [r["filter_ate"] / r["gnss_ate"] for r in rows]
    summary = {k: mean(k) for k in ["filter_ate", "gnss_ate", "filter_v", "gnss_v", "tilt",
                                    "yaw", "nees_full", "nees_pos", "coverage"]}
    summary["ate_ratio_mean"] = summary["filter_ate"] / summary["gnss_ate"]
    summary["ate_ratio_max"] = max(ratios)
    summary["seeds_worse_than_gnss"] = sum(1 for x in ratios if x > 1.0)
    variant = " no-mag" if a.no_mag else (" calibrate" if a.calibrate else "")
    print(f"| {a.scenario} {a.profile}{variant} seeds {a.seeds} "
          f"| {summary['filter_ate']:.2f} | {summary['gnss_ate']:.2f} "
          f"| {summary['ate_ratio_mean']:.2f} (max {summary['ate_ratio_max']:.2f}) "
          f"| {summary['filter_v']:.2f} / {summary['gnss_v']:.2f} | {summary['tilt']:.2f} "
          f"| {summary['yaw']:.2f} | {summary['nees_full']:.1f} | {summary['coverage']:.3f} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"rows": rows, "summary": summary}, f, indent=1)


if __name__ == "__main__":
    main()
