"""framework/workers.py: jobs in forked processes (and as Ray tasks, where Ray is installed) give the
serial results in order, forward messages, say where each job ran, raise a job's error as itself, and
report a worker that dies; ``workers`` is a count or ray, and ray without Ray is refused with the config."""

import importlib.util
import os
import sys

import numpy as np
import pytest

from framework.errors import ConfigError, UserError
from framework.workers import can_fork, check_workers, run_jobs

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


def test_each_job_start_is_reported_with_where_it_ran():
    places = {1: [], 2: []}
    for workers in (1, 2):
        run_jobs(range(4), draws, workers=workers, on_start=lambda i, place, w=workers: places[w].append((i, place)))
    assert sorted(i for i, _ in places[2]) == [0, 1, 2, 3]
    assert {place["pid"] for _, place in places[1]} == {os.getpid()}
    assert os.getpid() not in {place["pid"] for _, place in places[2]}
    assert all(place["node"] is None and place["host"] for _, place in places[1] + places[2])


@pytest.mark.parametrize(
    "value, message",
    [
        (0, "workers: must be >= 1, got 0"),
        ("many", "workers: a number of processes (>= 1) or ray, got 'many'"),
        (True, "workers: a number of processes (>= 1) or ray, got True"),
    ],
)
def test_a_workers_value_that_is_no_count_nor_ray_is_refused(value, message):
    with pytest.raises(ConfigError) as raised:
        check_workers(value)
    assert str(raised.value) == message


@pytest.mark.skipif(importlib.util.find_spec("ray") is not None, reason="Ray is installed here")
def test_workers_ray_without_ray_is_refused_in_one_line_saying_how_to_install_it():
    """The schemas' check (evolve's: ``runner.workers: ... (runner 'evolve')`` at ``--cfg job``)."""
    with pytest.raises(ConfigError) as raised:
        check_workers("ray")
    assert str(raised.value) == (
        "workers: ray needs Ray. Ray is not installed: pip install -e '.[ray]' "
        "(or `make ray-setup`, which builds .venv-ray)"
    )
    assert "ray" not in sys.modules


# Ray: a local instance of its own (``ray_address=local``), where the [ray] extra is installed (`make ray-test`).
needs_ray = pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="the [ray] extra is not installed")


@pytest.mark.ray
@needs_ray
def test_ray_tasks_give_the_serial_results_and_messages_and_say_on_which_node_each_ran():
    messages, places = [], {}
    serial = run_jobs(range(4), draws, workers=1)
    on_ray = run_jobs(
        range(4),
        draws,
        workers="ray",
        ray_address="local",
        on_message=lambda i, m: messages.append((i, m)),
        on_start=places.__setitem__,
    )
    for a, b in zip(serial, on_ray):
        assert a["job"] == b["job"] and (a["draws"] == b["draws"]).all()
    for i in range(4):
        assert [m for j, m in messages if j == i] == [(i, 0), (i, 1), (i, 2)]
    assert sorted(places) == [0, 1, 2, 3]
    assert all(place["node"] and place["pid"] != os.getpid() for place in places.values())
    assert "ray" in sys.modules and not sys.modules["ray"].is_initialized()  # the instance it started is gone


@pytest.mark.ray
@needs_ray
def test_a_ray_job_error_is_raised_in_the_parent_as_itself_with_the_task_traceback():
    with pytest.raises(UserError, match="job 3 has a bad value") as caught:
        run_jobs(range(5), fail_on_three, workers="ray", ray_address="local")
    assert any("in Ray task on" in note and "fail_on_three" in note for note in caught.value.__notes__)
