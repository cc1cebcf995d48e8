"""framework/workers.py: jobs in forked processes give the serial results in order, forward messages,
raise a job's error as itself, and report a worker that dies."""

import os

import numpy as np
import pytest

from framework.errors import UserError
from framework.workers import can_fork, run_jobs

pytestmark = pytest.mark.skipif(not can_fork(), reason="this platform cannot fork worker processes")


def draws(job, send):
    rng = np.random.default_rng(job)
    for k in range(3):
        send((job, k))
    return {"job": job, "pid": os.getpid(), "draws": rng.standard_normal(4)}


def test_results_and_messages_are_those_of_the_serial_loop_in_order():
    messages = {1: [], 2: []}
    serial = run_jobs(range(6), draws, workers=1, on_message=lambda i, m: messages[1].append((i, m)))
    forked = run_jobs(range(6), draws, workers=3, on_message=lambda i, m: messages[2].append((i, m)))
    assert [r["job"] for r in forked] == list(range(6))
    for a, b in zip(serial, forked):
        assert (a["draws"] == b["draws"]).all()
    assert {r["pid"] for r in serial} == {os.getpid()}
    assert os.getpid() not in {r["pid"] for r in forked}
    # every job's messages arrive, tagged with its index and in the order it sent them
    for i in range(6):
        assert [m for j, m in messages[2] if j == i] == [(i, 0), (i, 1), (i, 2)]
    assert sorted(messages[1]) == sorted(messages[2])


def fail_on_three(job, send):
    if job == 3:
        raise UserError(f"job {job} has a bad value")
    return job


def test_a_job_error_is_raised_in_the_parent_as_itself_with_the_worker_traceback():
    with pytest.raises(UserError, match="job 3 has a bad value") as caught:
        run_jobs(range(5), fail_on_three, workers=2)
    assert any("in worker process" in note and "fail_on_three" in note for note in caught.value.__notes__)


def die_on_two(job, send):
    if job == 2:
        os._exit(9)
    return job


def test_a_worker_that_dies_is_an_error_naming_its_exit_code():
    with pytest.raises(RuntimeError, match="exit code 9"):
        run_jobs(range(4), die_on_two, workers=2)
