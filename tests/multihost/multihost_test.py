#!/usr/bin/python3
"""Vantage on two hosts, on one machine: two network namespaces ("robot" and "compute", the
addresses of config/hosts/two-hosts.yaml) joined by link_emulator's user-space link, one
vantage_launch per host with the host plan and one run id, a bounded bunny run.

Prints what crossed the link per iteration, by DDS topic and direction (measured at the link,
repairs and every receiving process's copy included), the map deltas against a full map each
time, and each topic's latency across the link. Asserts that the run completes (both launchers
exit 0, the compute host's on its own when the coordinator finishes), every view is done with 0
collisions, the expected topics crossed and no DDS multicast; that every map delta mapping
published reached the robot host (what the link lost was sent again), nbv's replica ends on
mapping's last map (motion's on the last one a plan asked for, or later), and no view or motion
was planned on an older map than the one asked for. With --delay-ms/--loss/--partition-at the
link is faulty (a partition of --partition-s seconds starts when iteration --partition-at is
printed); then it also asserts that the partition happened and that packets were lost.

Every packet delivered across the link is captured (link_emulator --capture, a pcap file), and the
capture is searched for runs of 8 consecutive range values (float32, as CDR carries them) of range
images the robot host recorded: a plain run must show them, a --secure run (DDS Security on both
hosts, identities of one CA copied to each host without its key, discovery by unicast to the plan's
addresses) none; there the link meter must read no topic at all, and the participants'
announcements (DDS Security leaves them in clear) must show the compute host's certificate names.

Needs root (network namespaces, TUN devices): without it, exits 77 (ctest: skipped) saying so.
Uses nothing but the namespaces and devices it creates (names carry this process's id), and
removes them however it ends; namespaces left by a killed earlier run are removed at start.
Standard library only (Debian's python3, which fastdds-tools depends on).
"""

import argparse
import json
import os
import re
import shutil
import signal
import statistics
import struct
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from netns import ADDRESS, Processes, TwoHosts  # noqa: E402


def iterations_printed(out_file):
    """The last iteration number the coordinator printed (the launcher's stdout)."""
    last = 0
    try:
        for line in out_file.read_text(errors="replace").splitlines():
            m = re.match(r"\s*(\d+) (modelling|exploration)", line)
            if m:
                last = int(m.group(1))
    except FileNotFoundError:
        pass
    return last


def read_traffic(file):
    rows = []
    lines = file.read_text().splitlines()
    header = lines[0].split("\t")
    for line in lines[1:]:
        rows.append(dict(zip(header, line.split("\t"))))
    return rows


def mcap_messages(mcap_tool, recording, topics):
    cmd = [str(mcap_tool), "cat", str(recording)]
    for t in topics:
        cmd += ["--topic", t]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"vantage_mcap cat {recording}: {r.stderr.strip()}")
    return [json.loads(line) for line in r.stdout.splitlines() if line.startswith("{")]


def udp_payloads(pcap):
    """The UDP payloads of a raw-IPv4 pcap file (link_emulator --capture), IP fragments joined."""
    data = pcap.read_bytes()
    payloads, fragments = [], {}
    at = 24  # the file header
    while at + 16 <= len(data):
        length = struct.unpack_from("<I", data, at + 8)[0]
        ip = data[at + 16:at + 16 + length]
        at += 16 + length
        if len(ip) < 20 or ip[0] >> 4 != 4 or ip[9] != 17:
            continue
        header = (ip[0] & 0x0F) * 4
        total = struct.unpack_from(">H", ip, 2)[0]
        flags_offset = struct.unpack_from(">H", ip, 6)[0]
        more, offset = bool(flags_offset & 0x2000), (flags_offset & 0x1FFF) * 8
        body = ip[header:total]
        if not more and offset == 0:
            payloads.append(body[8:])
            continue
        key = (ip[12:20], ip[4:6])
        parts = fragments.setdefault(key, {})
        parts[offset] = (body, more)
        joined, end = b"", 0
        while end in parts:
            piece, last_more = parts[end]
            joined += piece
            end += len(piece)
            if not last_more:
                payloads.append(joined[8:])
                del fragments[key]
                break
    return payloads


def range_needles(mcap_tool, recording, images=2, runs=16, run=8):
    """`runs` runs of `run` consecutive finite, not all equal, range values (float32 little endian)
    spread over each of the first `images` range images of a recording that have them (an image of
    a view that misses everything has none)."""
    cmd = [str(mcap_tool), "cat", str(recording), "--topic", "vantage/sensor/range_image", "--full",
           "--limit", "20"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"vantage_mcap cat {recording}: {r.stderr.strip()}")
    needles = []
    for line in r.stdout.splitlines():
        if not line.startswith("{") or len(needles) == images * runs:
            continue
        ranges = json.loads(line)["message"]["ranges_m"]
        found = []
        for k in range(runs):
            for i in range(len(ranges) * k // runs, len(ranges) - run + 1):
                window = ranges[i:i + run]
                if all(isinstance(v, (int, float)) and v == v and abs(v) != float("inf") for v in window) \
                        and len(set(window)) > 1:
                    found.append(struct.pack(f"<{run}f", *window))
                    break
        if len(found) == runs:
            needles += found
    return needles


def make_identities(source, bin_dir, work):
    """One CA and every identity, made once on a "CA machine" (a folder of the work folder); each host
    gets a copy of the identity folders without the CA's key, as docs/security.md says to deploy them."""
    made = work / "ca-machine"
    r = subprocess.run([str(source / "deploy" / "security" / "make_identities.sh"), str(made), "--bin", str(bin_dir)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"make_identities.sh: exit {r.returncode}: {r.stderr.strip()}")
    folders = {}
    for host in ("robot", "compute"):
        folders[host] = work / f"{host}-identities"
        shutil.copytree(made, folders[host], ignore=shutil.ignore_patterns("ca"))
    return folders


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", required=True, type=Path)
    ap.add_argument("--source", required=True, type=Path)
    ap.add_argument("--work", required=True, type=Path)
    ap.add_argument("--name", default="run")
    ap.add_argument("--scene", default="bunny")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-views", type=int, default=12, help="0: the coordinator's default (a full run)")
    ap.add_argument("--delay-ms", type=float, default=0.0)
    ap.add_argument("--loss", type=float, default=0.0)
    ap.add_argument("--partition-at", type=int, default=0, help="iteration at which to cut the link (0: never)")
    ap.add_argument("--partition-s", type=float, default=5.0)
    ap.add_argument("--timeout", type=float, default=480.0, help="the robot host's run, s")
    ap.add_argument("--deterministic", action="store_true", help="vantage_launch --deterministic on both hosts")
    ap.add_argument("--secure", action="store_true", help="vantage_launch --secure on both hosts (DDS Security)")
    ap.add_argument("--keep", action="store_true", help="keep the work folder of a passing run")
    a = ap.parse_args()

    if os.geteuid() != 0:
        print("SKIP: the multi-host tests need root (they create network namespaces and TUN devices); "
              "run ctest -L multihost as root to run them")
        return 77

    tag = str(os.getpid())
    work = a.work / f"{a.name}-{tag}"
    work.mkdir(parents=True, exist_ok=True)
    run_id = f"multihost-{a.name}-{tag}"
    plan = a.source / "config" / "hosts" / "two-hosts.yaml"
    procs = Processes()
    failures = []
    hosts = None

    def check(ok, what):
        print(("ok:   " if ok else "FAIL: ") + what)
        if not ok:
            failures.append(what)

    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    try:
        hosts = TwoHosts(a.bin, work, tag, procs, a.delay_ms, a.loss, a.seed, a.partition_s, work / "link.pcap")
        emulator = hosts.link
        ns = hosts.ns
        print(f"hosts: {ns['robot']} ({ADDRESS['robot']}), {ns['compute']} ({ADDRESS['compute']}); link: "
              f"delay {a.delay_ms} ms, loss {a.loss * 100:g} %"
              + (f", a {a.partition_s:g} s partition at iteration {a.partition_at}" if a.partition_at else ""))
        sys.stdout.flush()

        launch = [str(a.bin / "vantage_launch"), "--host-plan", str(plan), "--run-id", run_id, "--scene", a.scene,
                  "--seed", str(a.seed)]
        if a.max_views > 0:
            launch += ["--max-views", str(a.max_views)]
        if a.deterministic:
            launch.append("--deterministic")
        secure = {"robot": [], "compute": []}
        if a.secure:
            identities = make_identities(a.source, a.bin, work)
            secure = {h: ["--secure", "--security-dir", str(identities[h])] for h in identities}
            # A folder without the identities is refused on a host of a plan (it would make this
            # host's own CA, which the other host does not trust), before anything is started.
            (work / "no-identities").mkdir()
            r = subprocess.run(hosts.exec("robot", launch + ["--host", "robot", "--secure", "--security-dir",
                                                              str(work / "no-identities"), "--out",
                                                              str(work / "refused")]),
                               capture_output=True, text=True, timeout=60)
            check(r.returncode == 2 and "copied to every host" in r.stderr and not (work / "refused").exists(),
                  f"an empty --security-dir on a plan's host is refused (exit {r.returncode}: {r.stderr.strip()})")
        compute = procs.start("compute", hosts.exec("compute", launch + secure["compute"] + [
            "--host", "compute", "--out", str(work / "compute")]), work / "compute.out")
        robot = procs.start("robot", hosts.exec("robot", launch + secure["robot"] + [
            "--host", "robot", "--out", str(work / "robot")]), work / "robot.out")
        started = time.monotonic()
        partitioned_at = None
        while robot.poll() is None:
            if time.monotonic() - started > a.timeout:
                raise RuntimeError(f"the run did not end within {a.timeout:g} s")
            if a.partition_at and partitioned_at is None and iterations_printed(work / "robot.out") >= a.partition_at:
                emulator.send_signal(signal.SIGUSR1)
                partitioned_at = iterations_printed(work / "robot.out")
                print(f"link cut for {a.partition_s:g} s after iteration {partitioned_at}")
                sys.stdout.flush()
            time.sleep(0.2)
        run_s = time.monotonic() - started
        try:
            compute.wait(60)
        except subprocess.TimeoutExpired:
            pass
        compute_ended = compute.poll() is not None
        hosts.stop_link()

        robot_out = (work / "robot.out").read_text(errors="replace")
        compute_out = (work / "compute.out").read_text(errors="replace")
        print("--- robot host (vantage_launch) ---\n" + robot_out.rstrip())
        print("--- compute host (vantage_launch) ---\n" + compute_out.rstrip())
        check(robot.returncode == 0, f"the robot host's launcher exited 0 (got {robot.returncode})")
        check(compute_ended and "has finished: stopping this host's services" in compute_out,
              "the compute host's launcher ended on its own when the coordinator finished")
        check(compute.returncode == 0, f"the compute host's launcher exited 0 (got {compute.returncode})")

        record = json.loads((work / "robot" / "run.json").read_text())
        views = len(record["iterations"])
        collisions = sum(1 for it in record["iterations"] if it.get("collision"))
        print(f"run: {views} views in {run_s:.0f} s, termination: {record.get('termination')}, "
              f"collisions {record.get('collisions', collisions)}")
        if a.max_views > 0:
            check(views == a.max_views, f"every view done ({views} of {a.max_views})")
        check(record.get("collisions", collisions) == 0, "0 collisions")
        report = work / "robot" / "report.json"
        check(report.exists(), "the robot host wrote the run's report (report.json)")
        if report.exists():
            r = json.loads(report.read_text())
            truth = r["iterations"][-1].get("ground_truth", {}) if r.get("iterations") else {}
            print(f"report: scannable coverage {100 * truth.get('scannable_coverage', 0):.1f} % "
                  f"(registered to the object: {100 * r.get('final_registered', {}).get('scannable_coverage', 0):.1f} %), "
                  f"{r.get('exploration_views')} exploration views, {r.get('scans_never_fused')} scans never fused")

        # What crossed the link.
        link = json.loads((work / "link.json").read_text())
        rows = read_traffic(work / "traffic.tsv")
        per_iter = max(views, 1)
        names = {"a_to_b": "robot -> compute", "b_to_a": "compute -> robot"}
        print(f"\nlink, per direction (IP bytes): robot -> compute {link['a_to_b']['bytes']} B in "
              f"{link['a_to_b']['packets']} packets, compute -> robot {link['b_to_a']['bytes']} B in "
              f"{link['b_to_a']['packets']} packets; lost to loss {link['a_to_b']['lost_packets']} + "
              f"{link['b_to_a']['lost_packets']} packets, to partitions {link['a_to_b']['partition_packets']} + "
              f"{link['b_to_a']['partition_packets']}; multicast {link['a_to_b']['multicast_packets']} + "
              f"{link['b_to_a']['multicast_packets']} packets")
        check(link["a_to_b"]["multicast_packets"] + link["b_to_a"]["multicast_packets"] == 0,
              "no DDS multicast crossed the link (UDP to 224.0.0.0/4; discovery through the server"
              + (", or by unicast to the plan's addresses)" if a.secure else ")"))
        print(f"\nwhat crossed the link per iteration ({views} iterations), by topic; data = datagrams with samples "
              "(repairs included), control = heartbeats, acknowledgements, gaps; latency = source timestamp to the last "
              "fragment delivered across the link")
        print(f"{'direction':<17} {'topic':<32} {'samples':>8} {'data_B/it':>11} {'ctrl_B/it':>10} "
              f"{'lat_med_ms':>10} {'lat_p95_ms':>10} {'lat_max_ms':>10}")
        for row in sorted(rows, key=lambda r: (r["direction"], -int(r["data_bytes"]) - int(r["control_bytes"]))):
            print(f"{names[row['direction']]:<17} {row['topic']:<32} {int(row['samples']):>8} "
                  f"{int(row['data_bytes']) / per_iter:>11.0f} {int(row['control_bytes']) / per_iter:>10.0f} "
                  f"{float(row['latency_median_ms']):>10.2f} {float(row['latency_p95_ms']):>10.2f} "
                  f"{float(row['latency_max_ms']):>10.2f}")
        by = {(r["direction"], r["topic"]): r for r in rows}
        expected = [("a_to_b", "vantage/sensor/range_image"), ("a_to_b", "vantage/motion/request"),
                    ("b_to_a", "vantage/map/delta"), ("b_to_a", "vantage/map/snapshot"),
                    ("b_to_a", "vantage/motion/result"), ("b_to_a", "vantage/status")]
        if a.secure:
            # Every RTPS message between authenticated participants is encrypted: the meter learns no
            # topic (topic discovery included) and so names none.
            named = sorted({r["topic"] for r in rows if r["topic"].startswith("vantage/")})
            check(not named, f"the link meter read no topic from the encrypted traffic ({named or 'none'})")
            check(link["a_to_b"]["bytes"] > 1_000_000 and link["b_to_a"]["bytes"] > 100_000,
                  "the run's traffic crossed the link both ways (range images one way, maps the other)")
        for d, t in ([] if a.secure else expected):
            r = by.get((d, t))
            check(r is not None and int(r["samples"]) > 0 and int(r["data_bytes"]) > 0,
                  f"{t} crossed {names[d]} ({r['samples'] + ' samples, ' + r['data_bytes'] + ' B' if r else 'nothing'})")

        # What an eavesdropper on the link saw: the range values in clear in a plain run, none secured.
        payloads = udp_payloads(work / "link.pcap")
        wire = b"\0".join(payloads)
        needles = range_needles(a.bin / "vantage_mcap", work / "robot" / "run.mcap")
        found = sum(1 for n in needles if n in wire)
        print(f"\ncapture of the link: {len(payloads)} datagrams, {len(wire)} B; {found} of {len(needles)} runs of 8 "
              "range values of two range images found in them")
        check(len(needles) == 32, f"32 runs of range values taken from the recording ({len(needles)})")
        if a.secure:
            check(found == 0, f"no range values in clear on the link ({found} of {len(needles)} found)")
            # The control: the capture does hold the compute host's announcements, whose identity
            # tokens carry its certificates' subjects in clear.
            check(b"CN=vantage.mapping" in wire and b"CN=vantage.motion" in wire,
                  "the capture holds the compute host's participant announcements (certificate subjects in clear)")
        else:
            # A run of 8 may straddle two of a sample's fragments: a few may be missed.
            check(found >= 0.9 * len(needles), f"the range values cross the link in clear ({found} of {len(needles)})")

        # The deltas against a full map each time (mapping logs each snapshot's size).
        snapshots = [int(m) for m in re.findall(r"snapshot of map version \d+ published \((\d+) B\)",
                                                 (work / "compute" / "logs" / "mapping.log").read_text())]
        delta = by.get(("b_to_a", "vantage/map/delta"))
        if delta and snapshots:
            n = int(delta["samples"])
            full = n * statistics.mean(snapshots)
            print(f"\nmap deltas across the link: {int(delta['data_bytes'])} B for {n} delivered deltas "
                  f"({int(delta['data_bytes']) / per_iter:.0f} B per iteration); a full map each time would be "
                  f"{n} x {statistics.mean(snapshots):.0f} B (mean snapshot) = {full:.0f} B: the deltas cost "
                  f"{100 * int(delta['data_bytes']) / full:.1f} % of that")

        if a.partition_at:
            check(partitioned_at is not None and len(link["partitions"]) == 1 and
                  link["a_to_b"]["partition_packets"] + link["b_to_a"]["partition_packets"] > 0,
                  f"the link was cut once ({link['partitions']}), "
                  f"{link['a_to_b']['partition_packets'] + link['b_to_a']['partition_packets']} packets dropped")
            check(link["a_to_b"]["lost_packets"] + link["b_to_a"]["lost_packets"] > 0 or a.loss == 0,
                  "packets were lost to the link's loss")
        # Every replica ends on mapping's last map (what the partition lost was repaired), and no
        # view or motion was planned on a map older than the one it was asked for.
        mcap = a.bin / "vantage_mcap"
        statuses = {}
        for m in mcap_messages(mcap, work / "robot" / "run.mcap", ["vantage/status"]):
            statuses[m["message"]["service"]] = m["message"]
        versions = {s: int(statuses[s]["map_version"]) for s in ("mapping", "nbv", "motion") if s in statuses}
        # Every delta mapping published arrived on the robot host (its recorder, beside nbv): what
        # the link lost, the partition included, was sent again.
        published = set(int(v) for v in re.findall(r"-> map version (\d+)",
                                                    (work / "compute" / "logs" / "mapping.log").read_text()))
        arrived = set(int(m["message"]["new_version"])
                      for m in mcap_messages(mcap, work / "robot" / "run.mcap", ["vantage/map/delta"]))
        check(published and published <= arrived,
              f"every map delta mapping published reached the robot host ({len(published & arrived)} of "
              f"{len(published)})")
        requests = {}
        stale = []
        answered = {"view": 0, "plan": 0}
        for m in mcap_messages(mcap, work / "robot" / "run.mcap", ["vantage/nbv/request", "vantage/nbv/candidates",
                                                                    "vantage/motion/request", "vantage/motion/result"]):
            msg = m["message"]
            if m["topic"] in ("vantage/nbv/request", "vantage/motion/request"):
                requests[(m["topic"].split("/")[1], msg["request_id"])] = int(msg["map_version"])
            elif m["topic"] == "vantage/nbv/candidates" and msg["status"] == "kViewPlanOk":
                asked = requests.get(("nbv", msg["request_id"]))
                answered["view"] += 1
                if asked is None or int(msg["map_version"]) != asked:
                    stale.append(f"view plan {msg['request_id']}: map {msg['map_version']}, asked {asked}")
            elif m["topic"] == "vantage/motion/result" and msg["status"] == "kPlanOk":
                asked = requests.get(("motion", msg["request_id"]))
                answered["plan"] += 1
                if asked is None or int(msg["map_version"]) < asked:
                    stale.append(f"motion plan {msg['request_id']}: map {msg['map_version']}, asked {asked}")
        # nbv (across the link from mapping) answers the last scan's view plan: it must end on mapping's
        # last map. motion (beside mapping) need not have applied the last scan's delta, which no motion
        # plan asked for, before it was stopped: it must end on the last map a plan asked for, or later.
        last_asked = max((v for (service, _), v in requests.items() if service == "motion"), default=0)
        check(len(versions) == 3 and versions["nbv"] == versions["mapping"] and versions["motion"] >= last_asked,
              f"nbv ends on mapping's last map version, motion on the last one a plan asked for or later ({versions}; "
              f"last asked of motion {last_asked})")
        check(not stale and answered["view"] > 0 and answered["plan"] > 0,
              f"{answered['view']} view plans on the map version asked and {answered['plan']} motion plans on it or a "
              f"newer one" + (": " + "; ".join(stale[:5]) if stale else ""))
        gaps = {}
        for host, service in (("robot", "nbv"), ("compute", "motion")):
            text = (work / host / "logs" / f"{service}.log").read_text(errors="replace")
            gaps[service] = len(re.findall(r"gap", text))
        print(f"map version gaps logged (each repaired from a snapshot): {gaps}")
    except Exception as e:  # noqa: BLE001: any failure of the set-up is the test's failure
        failures.append(f"{type(e).__name__}: {e}")
        print(f"FAIL: {type(e).__name__}: {e}")
    finally:
        procs.stop_all()
        left = hosts.close() if hosts else []
    if left:
        print(f"FAIL: namespaces left behind: {left}")
        failures.append("cleanup")
    print(f"\nwork folder: {work}")
    if failures:
        print(f"{len(failures)} check(s) failed")
        return 1
    if not a.keep:
        subprocess.run(["rm", "-rf", str(work)])
    return 0


if __name__ == "__main__":
    sys.exit(main())
