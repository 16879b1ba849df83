"""Two test "hosts" on one machine: network namespaces robot and compute (the addresses of
config/hosts/two-hosts.yaml) joined by link_emulator's user-space link. Names carry the test's
process id; everything is removed however the test ends (processes die with it by a parent-death
signal, namespaces are deleted in close() and, if the test was killed, by the next test's sweep).
"""

import ctypes
import re
import signal
import subprocess
import time
from pathlib import Path

PR_SET_PDEATHSIG = 1
NS_PREFIX = "vantage-mh"
HOSTS = ("robot", "compute")
ADDRESS = {"robot": "10.231.0.1", "compute": "10.231.0.2"}  # config/hosts/two-hosts.yaml


def die_with_parent():
    # Every process started here ends when the test does, even by SIGKILL (ctest's timeout).
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def run(*cmd, check=True):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if check and r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {r.returncode}: {r.stderr.strip()}")
    return r


def sweep_stale_namespaces():
    """Namespaces of earlier test runs whose process is gone (a SIGKILLed test)."""
    netns = Path("/run/netns")
    if not netns.is_dir():
        return
    for entry in netns.iterdir():
        m = re.fullmatch(NS_PREFIX + r"(\d+)-(robot|compute)", entry.name)
        if m and not Path(f"/proc/{m.group(1)}").exists():
            run("ip", "netns", "del", entry.name, check=False)


class Processes:
    """Processes started by the test, each with its log; stopped in reverse order."""

    def __init__(self):
        self.procs = []

    def start(self, name, cmd, log, **kwargs):
        f = open(log, "w")
        p = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, preexec_fn=die_with_parent, **kwargs)
        self.procs.append((name, p))
        return p

    def stop_all(self, sig=signal.SIGINT, grace_s=30):
        for _, p in reversed(self.procs):
            if p.poll() is None:
                p.send_signal(sig)
        deadline = time.monotonic() + grace_s
        for _, p in reversed(self.procs):
            try:
                p.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


class TwoHosts:
    """The namespaces and the link. `exec(host, cmd)` is cmd run inside host's namespace."""

    def __init__(self, bin_dir, work, tag, procs, delay_ms=0.0, loss=0.0, seed=1, partition_s=5.0, capture=None):
        self.ns = {h: f"{NS_PREFIX}{tag}-{h}" for h in HOSTS}
        dev = {"robot": f"vmr{tag}", "compute": f"vmc{tag}"}
        self.work = work
        sweep_stale_namespaces()
        self.link = procs.start("link", [
            str(bin_dir / "link_emulator"), "--dev-a", dev["robot"], "--dev-b", dev["compute"],
            "--delay-ms", str(delay_ms), "--loss", str(loss), "--seed", str(seed),
            "--partition-s", str(partition_s), "--stats", str(work / "link.json"),
            "--traffic", str(work / "traffic.tsv"), "--ready", str(work / "link.ready")]
            + (["--capture", str(capture)] if capture else []), work / "link.log")
        deadline = time.monotonic() + 10
        while not (work / "link.ready").exists():
            if self.link.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("link_emulator did not start: " + (work / "link.log").read_text())
            time.sleep(0.05)
        for h in HOSTS:
            other = "compute" if h == "robot" else "robot"
            run("ip", "netns", "add", self.ns[h])
            run("ip", "link", "set", dev[h], "netns", self.ns[h])
            run("ip", "-n", self.ns[h], "addr", "add", ADDRESS[h], "peer", ADDRESS[other] + "/32", "dev", dev[h])
            run("ip", "-n", self.ns[h], "link", "set", dev[h], "up")
            run("ip", "-n", self.ns[h], "link", "set", "lo", "up")

    def exec(self, host, cmd):
        return ["ip", "netns", "exec", self.ns[host]] + list(cmd)

    def stop_link(self):
        if self.link.poll() is None:
            self.link.send_signal(signal.SIGTERM)
            self.link.wait(10)

    def close(self):
        for h in HOSTS:
            run("ip", "netns", "del", self.ns[h], check=False)
        return [h for h in HOSTS if Path(f"/run/netns/{self.ns[h]}").exists()]
