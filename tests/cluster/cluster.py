"""A two-node Ray cluster on this machine, for `make cluster-test`: a head and a second node, each its own
`ray start --block` process (one CPU each, a custom resource naming it), the second node on another
loopback address (127.0.0.2) so that the parent's driver attaches to the head; free ports only, a temp
dir of its own. Every process of a node carries a marker in its environment (Ray's workers rename their
command lines), by which it is killed with the node and checked gone when the cluster stops."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RAY = str(Path(sys.executable).with_name("ray"))
HEAD_IP, SECOND_IP = "127.0.0.1", "127.0.0.2"
NODES = ("head", "second")  # the custom resource naming a node: node_head, node_second
MARKER = "EMBODIED_CLUSTER_NODE"  # in the environment of every process of a node: <temp dir>:<node>


def free_port(host: str = "127.0.0.1") -> int:
    with socket.socket() as s:
        s.bind((host, 0))
        return s.getsockname()[1]


class LocalCluster:
    def __init__(self):
        self.temp_dir = Path(tempfile.mkdtemp(prefix="embray-", dir="/tmp"))  # Ray's socket paths must stay short
        self.port = free_port()
        self.address = f"{HEAD_IP}:{self.port}"
        self.processes: dict[str, subprocess.Popen] = {}
        self.nodes: dict[str, str] = {}  # node name -> Ray node id

    def start(self) -> None:
        """The head, then the second node, each alive before the next step."""
        self.start_node("head")
        self.wait_for_nodes(1)
        self.start_node("second")
        self.nodes = self.wait_for_nodes(2)

    def env(self, node: str | None = None) -> dict[str, str]:
        """The environment of a command run against this cluster; of a node's processes with ``node``
        (inherited by its raylet and its workers, so that they are found by it: ``pids``)."""
        env = {**os.environ, "RAY_ADDRESS": self.address, "RAY_USAGE_STATS_ENABLED": "0"}
        return env if node is None else {**env, MARKER: f"{self.temp_dir}:{node}"}

    def start_node(self, name: str) -> None:
        ip = HEAD_IP if name == "head" else SECOND_IP
        args = [RAY, "start", "--block", "--num-cpus=1", f"--resources={json.dumps({f'node_{name}': 1})}"]
        args += [f"--node-ip-address={ip}", f"--temp-dir={self.temp_dir}", "--disable-usage-stats"]
        args += [f"--dashboard-agent-listen-port={free_port()}", f"--metrics-export-port={free_port()}"]
        if name == "head":
            args += ["--head", f"--port={self.port}", "--include-dashboard=false", f"--dashboard-port={free_port()}"]
            args += [f"--ray-client-server-port={free_port()}"]
        else:
            args += [f"--address={self.address}"]
        env = self.env(name)
        if name == "head":  # the GCS declares a silent node dead after about 3 s, not Ray's 30 s
            env.update(RAY_health_check_period_ms="1000", RAY_health_check_timeout_ms="1000")
            env.update(RAY_health_check_failure_threshold="3")
        with open(self.temp_dir / f"{name}.log", "w") as log:
            self.processes[name] = subprocess.Popen(
                args, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True
            )

    def wait_for_nodes(self, count: int, timeout: float = 120) -> dict[str, str]:
        """{node name: Ray node id} once ``count`` nodes are alive."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            nodes = self.alive_nodes()
            if len(nodes) >= count:
                return nodes
            for name, process in self.processes.items():
                if process.poll() is not None:
                    raise RuntimeError(f"ray start of node {name} exited with {process.returncode}: {self.log(name)}")
            time.sleep(1)
        raise TimeoutError(f"{count} Ray nodes not alive after {timeout} s")

    def alive_nodes(self) -> dict[str, str]:
        code = (
            "import json, ray; ray.init(logging_level='ERROR');"
            "print(json.dumps({r[5:]: n['NodeID'] for n in ray.nodes() if n['Alive'] for r in n['Resources'] if r.startswith('node_')}))"
        )
        out = subprocess.run([sys.executable, "-c", code], env=self.env(), capture_output=True, text=True, timeout=60)
        return json.loads(out.stdout.strip().splitlines()[-1]) if out.returncode == 0 and out.stdout.strip() else {}

    def log(self, name: str) -> str:
        return (self.temp_dir / f"{name}.log").read_text()[-2000:]

    def kill_node(self, name: str) -> None:
        """The node goes away as a crashed machine would: every process of it SIGKILLed at once."""
        process = self.processes.pop(name)
        for pid in self.pids(name):
            _kill(pid)
        process.wait()

    def pids(self, node: str | None = None) -> dict[int, str]:
        """{pid: command line} of every process of this cluster (of ``node``), found by its environment."""
        marker = f"{MARKER}={self.temp_dir}:{node or ''}".encode()
        found = {}
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit():
                continue
            try:
                environ = (entry / "environ").read_bytes()
                cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace").strip()
            except OSError:  # gone meanwhile
                continue
            if any(item.startswith(marker) for item in environ.split(b"\0")):
                found[int(entry.name)] = cmdline
        return found

    def running_job(self, node: str) -> int | None:
        """The pid of a worker of ``node`` running a job of ``framework.workers`` (Ray titles a worker
        process ``ray::<function>`` while it runs one), if any."""
        busy = [pid for pid, title in self.pids(node).items() if title.startswith("ray::_ray_job")]
        return busy[0] if busy else None

    def stop(self) -> dict[int, str]:
        """Every node stopped (SIGTERM: ``ray start --block`` takes its processes down), what remains
        SIGKILLed; returns what was still there after the SIGTERM, which should be nothing."""
        for process in self.processes.values():
            process.send_signal(signal.SIGTERM)
        for process in self.processes.values():
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                pass
        deadline = time.monotonic() + 15
        while (left := self.pids()) and time.monotonic() < deadline:
            time.sleep(0.5)
        for pid in left:
            _kill(pid)
        shutil.rmtree(self.temp_dir, ignore_errors=True)
        return left


def _kill(pid: int) -> None:
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
