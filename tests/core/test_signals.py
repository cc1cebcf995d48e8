"""Every Ctrl-C or SIGTERM, at any moment, ends a run as INTERRUPTED with 130/143; a killed sweep job is a failed job."""

import ctypes
import os
import signal
import subprocess
import sys
import time

import pytest

from framework import interrupts
from tests.conftest import FIXTURE_PLUGINS, ROOT, read_json

TOY = [f"plugins.paths=[{FIXTURE_PLUGINS}]", "runner=base_toy"]
ENV = {**os.environ, "EMBODIED_NO_PROGRESS": "1"}
ENV.pop("HYDRA_FULL_ERROR", None)


def start(*args):
    return subprocess.Popen(
        [sys.executable, "-m", "framework.cli", *args],
        cwd=ROOT,
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_at_any_moment_ends_the_command_with_its_code(tmp_path, sig, code):
    for moment in ("start-up", "run"):
        run = tmp_path / moment
        proc = start(*TOY, "runner.steps=400", "runner.sleep_s=0.05", f"hydra.run.dir={run}")
        if moment == "run":
            deadline = time.monotonic() + 60
            while not (run / "status.json").exists():
                assert time.monotonic() < deadline and proc.poll() is None
                time.sleep(0.02)
        time.sleep(1.0 if moment == "start-up" else 0.3)  # start-up: importing Hydra, composing; run: in the runner
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == code and "Traceback" not in err, (moment, proc.returncode, err)
        if moment == "run":
            assert read_json(run / "status.json")["status"] == "INTERRUPTED"


def test_a_signal_caught_inside_a_string_exec_still_ends_a_module_run_with_130(tmp_path):
    # What the start-up moment above hits by chance: the signal lands while a dataclass or namedtuple
    # is being built by exec at import, and ``python -m`` then died by SIGINT (-2) after printing 130's message.
    (tmp_path / "interrupted_in_exec.py").write_text(
        "import os, signal, sys\n"
        "from framework import interrupts\n"
        "interrupts.install()\n"
        "try:\n"
        "    exec('import os, signal, time\\nos.kill(os.getpid(), signal.SIGINT)\\ntime.sleep(5)')\n"
        "except KeyboardInterrupt as error:\n"
        "    interrupts.acknowledge()\n"
        "    code = interrupts.exit_code(error)\n"
        "interrupts.uninstall()\n"
        "sys.exit(code)\n"
    )
    env = {**ENV, "PYTHONPATH": f"{tmp_path}{os.pathsep}{ROOT}"}
    proc = subprocess.run([sys.executable, "-m", "interrupted_in_exec"], env=env, capture_output=True, text=True)
    assert proc.returncode == 130, proc.stderr


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_signal_swallowed_in_a_ctypes_callback_is_raised_again():
    # numba compiles through llvmlite's ctypes callbacks, which print "Exception ignored" and go on.
    callback = ctypes.CFUNCTYPE(None)(lambda: (os.kill(os.getpid(), signal.SIGINT), time.sleep(0.05)))
    interrupts.reset()
    interrupts.install()
    try:
        with pytest.raises(KeyboardInterrupt):
            callback()
            for _ in range(100):
                time.sleep(0.01)
        assert interrupts.requested() == signal.SIGINT
    finally:
        interrupts.acknowledge()
        interrupts.uninstall()
        interrupts.reset()


@pytest.mark.campaign
def test_a_killed_joblib_job_is_a_failed_job_and_the_sweep_goes_on(tmp_path):
    sweep = tmp_path / "sweep"
    proc = start(
        "-m",
        *TOY,
        "runner.steps=60",
        "runner.sleep_s=0.05",
        "seed=range(4)",
        f"hydra.sweep.dir={sweep}",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
    )
    deadline = time.monotonic() + 60
    while read_json(sweep / "0" / "status.json", {}).get("status") != "RUNNING":
        assert time.monotonic() < deadline and proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    os.kill(read_json(sweep / "0" / "status.json")["pid"], signal.SIGKILL)  # as the OOM killer would
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    statuses = [read_json(sweep / str(j) / "status.json")["status"] for j in range(4)]
    assert statuses == ["FAILED", "COMPLETED", "COMPLETED", "COMPLETED"], (statuses, err)
    assert "SIGKILL" in read_json(sweep / "0" / "status.json")["error"]
    assert "3 of 4 jobs completed (1 failed)" in (sweep / "summary.md").read_text()
    assert "Traceback" not in err
