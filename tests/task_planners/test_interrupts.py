"""Ctrl-C reaches the framework from inside any solver: CP-SAT and MiniZinc never turn it into a result."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from tests.conftest import ROOT
from tests.task_planners.conftest import needs_minizinc

INSTANCES = ROOT / "conf" / "instances"


def _default_sigint():
    # A child of a shell's background job inherits SIGINT ignored; a user's Ctrl-C is never ignored.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def interrupt_run(tmp_path, planner: str, instance: str, after_running_s: float):
    """Start a 20 s route run, send SIGINT once it has been running ``after_running_s`` seconds
    (past start-up and model building, inside the solver), return (exit code, seconds to exit)."""
    run = tmp_path / "run"
    cmd = [
        sys.executable,
        "-m",
        "framework.cli",
        "experiment=route",
        f"instance={INSTANCES / instance}",
        f"task_planner={planner}",
        "time_limit=20",
        f"hydra.run.dir={run}",
    ]
    env = {**os.environ, "EMBODIED_NO_PROGRESS": "1"}
    env.pop("HYDRA_FULL_ERROR", None)
    process = subprocess.Popen(
        cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint
    )
    try:
        deadline = time.monotonic() + 60
        while not (run / "status.json").exists():  # written when the run itself starts
            assert process.poll() is None and time.monotonic() < deadline, process.communicate()
            time.sleep(0.05)
        time.sleep(after_running_s)
        assert process.poll() is None, "the run ended before it was interrupted"
        children = solver_children(process.pid)
        sent = time.monotonic()
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=30)
        took = time.monotonic() - sent
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    status = json.loads((run / "status.json").read_text())["status"]
    return process.returncode, took, status, run, err, children


def solver_children(pid: int) -> list[int]:
    """The MiniZinc solve processes (not its short ``--version`` lookups) started by ``pid``."""
    out = subprocess.run(["ps", "-ww", "-o", "pid=,args=", "--ppid", str(pid)], capture_output=True, text=True).stdout
    return [int(line.split()[0]) for line in out.splitlines() if ".mzn" in line and "--time-limit" in line]


def alive(pid: int) -> bool:
    try:
        state = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


@pytest.mark.parametrize(
    "planner, instance, after",
    [
        ("cpsat_flow", "w100_c5_cap10.json", 2.0),  # the brief's case (on a fast machine: inside CP-SAT)
        ("cpsat_circuit", "w40_c3_cap7.json", 2.5),  # certainly inside CP-SAT's search (build: 0.1 s)
        ("lns", "w40_c3_cap7.json", 2.5),  # inside one of the LNS repairs
    ],
)
def test_ctrl_c_during_a_cp_sat_run_interrupts_it_promptly(tmp_path, planner, instance, after):
    code, took, status, run, err, _ = interrupt_run(tmp_path, planner, instance, after)
    assert code != 0 and took < 5.0, (code, took, err)
    assert status != "COMPLETED" and not (run / "plan.json").exists(), (status, err)


@needs_minizinc
def test_ctrl_c_during_a_minizinc_run_interrupts_it_and_its_solver(tmp_path):
    code, took, status, run, err, children = interrupt_run(tmp_path, "minizinc_flow", "w40_c3_cap7.json", 2.5)
    assert code != 0 and took < 5.0 and status != "COMPLETED" and not (run / "plan.json").exists(), err
    assert children, "MiniZinc was not running when the run was interrupted"
    time.sleep(0.5)
    survivors = [pid for pid in children if alive(pid)]
    for pid in survivors:
        os.kill(pid, signal.SIGTERM)
    assert not survivors, "MiniZinc outlived the run"


SOLVE_20_S = """
from framework.build import build
from plugins.task_planners.instances import load_instance
print("solving", flush=True)
build("task_planner", {"plugin": "minizinc_flow"}, seed=0).solve(load_instance(%r), 20)
print("RETURNED", flush=True)
"""


@needs_minizinc
def test_sigterm_to_a_plain_process_takes_minizinc_with_it(tmp_path):
    # No framework handler here: SIGTERM's default kills the process, and MiniZinc (in a process of its
    # own) used to run on, orphaned, for the rest of its time limit.
    script = SOLVE_20_S % str(INSTANCES / "w40_c3_cap7.json")
    process = subprocess.Popen([sys.executable, "-c", script], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        assert process.stdout.readline().strip() == "solving"
        deadline = time.monotonic() + 30
        children = []
        while not children and time.monotonic() < deadline:
            time.sleep(0.1)
            children = solver_children(process.pid)
        assert children, "MiniZinc never started"
        time.sleep(3.0)  # past its first burst of solutions: an orphan would not die of a broken pipe soon
        process.send_signal(signal.SIGTERM)
        out, _ = process.communicate(timeout=10)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == -signal.SIGTERM and "RETURNED" not in out
    time.sleep(0.5)
    survivors = [pid for pid in children if alive(pid)]
    for pid in survivors:  # do not leave them running when the test fails
        os.kill(pid, signal.SIGTERM)
    assert not survivors, "MiniZinc outlived the process"


def test_the_solver_parameters_leave_sigint_to_python():
    from ortools.sat import sat_parameters_pb2

    from framework.build import build

    assert "catch_sigint_signal" in sat_parameters_pb2.SatParameters.DESCRIPTOR.fields_by_name
    for name in ("cpsat_flow", "cpsat_circuit", "cpsat_automaton"):
        solver = build("task_planner", {"plugin": name}, seed=0).make_solver(1.0)
        assert solver.parameters.catch_sigint_signal is False


INTERRUPT_SOLVES = """
import os, signal, sys, threading
from framework.build import build
try:
    from plugins.task_planners.instances import load_instance
except ImportError:
    from framework.routing import load_instance
planner = build("task_planner", {"plugin": "lns"}, seed=0)
instance = load_instance(%r)
planner.solve(instance, 0.5)  # compiled and warm: the moments below fall in model building and in CP-SAT
for delay in (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0):
    threading.Timer(delay, os.kill, (os.getpid(), signal.SIGINT)).start()
    try:
        planner.solve(instance, 20)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
print("exiting", flush=True)
"""


def test_ctrl_c_in_cp_sat_never_leaves_its_search_running_at_exit():
    # Ctrl-C inside Thread.join marked the live CP-SAT thread stopped: the search ran on, and the exit
    # aborted ("terminate called without an active exception", exit 134) in about half the tries.
    script = INTERRUPT_SOLVES % str(INSTANCES / "w40_c3_cap7.json")
    done = subprocess.run(
        [sys.executable, "-c", script],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=_default_sigint,
    )
    assert done.returncode == 0 and "terminate called" not in done.stderr, done.stderr[-2000:]
    assert done.stdout.count("interrupted") == 10, done.stdout
