#!/usr/bin/env python3
"""The kill campaign: kill -9 of each service in turn, each in its own full bunny run, at a moment
drawn from the seed, and what each run reached (issue 30's must-show; the ctest cases of
System/Supervision do the same on 6-view runs). One command, outside CI (a full run takes 3-6 min):

    tests/system/kill_campaign.py --bin build/bin --seed 1 [--services nbv,coordinator] [--deterministic] [--out DIR]

For each service it starts `vantage_launch --scene bunny --seed SEED --no-record`, waits until
run.json records the drawn iteration (5-40; for arm_sim_moving, then until arm.state names a
trajectory), kills the service with SIGKILL and waits for the run to end. A run passes when the
launcher exits 0, the run ended on a criterion (not aborted), the registered model covers >= 95 %
of the scannable surface, 0 collisions, the service was restarted once, and at most one scan was
lost to the kill (a gap in the scan sequences, or a scan nbv never got and the coordinator took
again). Prints one line per run and a table; exits 1 when a run fails.
"""
import argparse
import json
import os
import random
import signal
import subprocess
import sys
import time

SERVICES = ["sensor_sim", "mapping", "registration", "motion", "nbv", "arm_sim", "arm_sim_moving", "coordinator"]


def iterations(out):
    try:
        with open(os.path.join(out, "run.json")) as f:
            return len(json.load(f)["iterations"])
    except (OSError, ValueError, KeyError):
        return 0  # not written yet (it is replaced atomically: never half a file)


def executing(out):
    try:
        with open(os.path.join(out, "arm.state")) as f:
            for line in f:  # "trajectory <id> <start time or ->"
                fields = line.split()
                if len(fields) >= 2 and fields[0] == "trajectory":
                    return int(fields[1]) != 0
    except (OSError, ValueError):
        pass
    return False


def pid_of(out, service):
    pid = None
    with open(os.path.join(out, "logs", "pids")) as f:
        for line in f:
            name, _, value = line.strip().partition(" ")
            if name == service:
                pid = int(value)
    return pid


def one_run(bin_dir, scene, seed, case, out, limit_s, extra):
    service = "arm_sim" if case == "arm_sim_moving" else case
    kill_at = random.Random(f"{seed}-{case}").randint(5, 40)
    log = open(out + ".log", "w")
    launcher = subprocess.Popen([os.path.join(bin_dir, "vantage_launch"), "--scene", scene, "--seed", str(seed),
                                 "--no-record", "--out", out] + extra, stdout=log, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + limit_s
    while launcher.poll() is None and iterations(out) < kill_at and time.monotonic() < deadline:
        time.sleep(0.2)
    if case == "arm_sim_moving":
        while launcher.poll() is None and not executing(out) and time.monotonic() < deadline:
            time.sleep(0.005)
    row = {"case": case, "kill_at": kill_at, "problems": []}
    if launcher.poll() is not None:
        row["problems"].append(f"the run ended before iteration {kill_at}" +
                               (" and a motion" if case == "arm_sim_moving" else ""))
    else:
        row["killed_after"] = iterations(out)
        os.kill(pid_of(out, service), signal.SIGKILL)
    try:
        code = launcher.wait(timeout=max(1.0, deadline - time.monotonic()))
    except subprocess.TimeoutExpired:
        launcher.send_signal(signal.SIGINT)
        code = launcher.wait()
        row["problems"].append(f"not ended within {limit_s:.0f} s")
    row["exit"] = code
    try:
        with open(os.path.join(out, "report.json")) as f:
            report = json.load(f)
    except (OSError, ValueError) as e:
        row["problems"].append(f"no report: {e}")
        return row
    its = report["iterations"]
    sequences = [it["scan_sequence"] for it in its]
    gaps = sum(b - a - 1 for a, b in zip(sequences, sequences[1:]) if b > a + 1)
    retaken = sum("scanning again" in it["note"] for it in its)
    row.update(views=report["views"], exploration=report["exploration_views"], collisions=report["collisions"],
               scannable=report.get("final_registered", {}).get("scannable_coverage", 0.0),
               lost=gaps + retaken, aborted=report["aborted"], termination=report["termination"],
               restarts=next((p.get("restarts", 0) for p in report["processes"] if p["name"] == service), 0))
    if code != 0:
        row["problems"].append(f"launcher exit {code}")
    if row["aborted"]:
        row["problems"].append("aborted: " + row["termination"])
    if row["scannable"] < 0.95:
        row["problems"].append(f"scannable coverage {100 * row['scannable']:.1f} % < 95 %")
    if row["collisions"] != 0:
        row["problems"].append(f"{row['collisions']} collisions")
    if row["restarts"] != 1:
        row["problems"].append(f"{service} restarted {row['restarts']} times")
    if row["lost"] > 1:
        row["problems"].append(f"{row['lost']} scans lost")
    return row


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--bin", default="build/bin", help="the folder of vantage_launch")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--scene", default="bunny")
    parser.add_argument("--services", default=",".join(SERVICES), help="comma-separated, of " + ", ".join(SERVICES))
    parser.add_argument("--out", default="runs/kill-campaign")
    parser.add_argument("--limit", type=float, default=1800.0, help="seconds one run may take")
    parser.add_argument("--deterministic", action="store_true",
                        help="runs in deterministic mode: the compute budget from fixed figures, so a loaded "
                             "machine does not turn modelling views into exploration (docs/deterministic.md)")
    args = parser.parse_args()
    cases = [c for c in args.services.split(",") if c]
    for c in cases:
        if c not in SERVICES:
            parser.error(f"--services: no case '{c}' (of {', '.join(SERVICES)})")
    os.makedirs(args.out, exist_ok=True)
    rows = []
    for i, case in enumerate(cases):
        out = os.path.abspath(os.path.join(args.out, f"{case}-seed{args.seed}"))
        subprocess.run(["rm", "-rf", out], check=True)
        start = time.monotonic()
        print(f"[{i + 1}/{len(cases)}] {case}: bunny seed {args.seed} ...", end="", flush=True)
        row = one_run(args.bin, args.scene, args.seed, case, out, args.limit, ["--deterministic"] if args.deterministic else [])
        row["seconds"] = time.monotonic() - start
        rows.append(row)
        print(f" {'ok' if not row['problems'] else 'FAILED: ' + '; '.join(row['problems'])} ({row['seconds']:.0f} s)",
              flush=True)
    print("\n| killed | at iteration | views (exploration) | scannable coverage | collisions | scans lost | restarts | exit | result |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['case']} | {r.get('killed_after', '-')} (drawn {r['kill_at']}) | {r.get('views', '-')} "
              f"({r.get('exploration', '-')}) | {100 * r.get('scannable', 0.0):.1f} % | {r.get('collisions', '-')} | "
              f"{r.get('lost', '-')} | {r.get('restarts', '-')} | {r['exit']} | "
              f"{'pass' if not r['problems'] else 'FAIL: ' + '; '.join(r['problems'])} |")
    return 1 if any(r["problems"] for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
