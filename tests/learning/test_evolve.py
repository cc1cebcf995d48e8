"""Task obstacle_avoidance (thesis 1.4.1) and runner evolve: fitness, batch layout, determinism, CLI
runs, kill-and-resume, corrupt checkpoints."""

import dataclasses
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from framework.build import resolve
from framework.errors import ConfigError
from plugins.tasks.base import step_score
from tests.conftest import ROOT
from tests.learning.builders import obstacle_avoidance

EMBODIED = [str(Path(sys.executable).with_name("embodied"))]
REDUCED = [
    "experiment=obstacle_avoidance_rbf",
    "runner.runs=2",
    "learner.generations=3",
    "learner.population=6",
    "task.steps=100",
    "runner.figure=false",
]


# ------------------------------------------------------------------------------------------ fitness
def test_step_score_on_hand_made_readings():
    assert step_score(1.0, 1.0, 0.0) == pytest.approx(1.0)  # full speed ahead, nothing near
    assert step_score(-1.0, -1.0, 0.0) == pytest.approx(1.0)  # |V|: backwards counts as moving
    assert step_score(1.0, -1.0, 0.0) == pytest.approx(0.0)  # spinning on the spot: dV = 1
    assert step_score(0.0, 0.0, 0.0) == pytest.approx(0.0)  # standing still
    assert step_score(0.6, 0.2, 0.0) == pytest.approx(0.4 * (1 - np.sqrt(0.2)))
    assert step_score(1.0, 1.0, 0.25) == pytest.approx(0.75)  # a wall near: 1 - i
    assert step_score(0.5, 0.5, 1.0) == pytest.approx(0.0)  # touching a wall


def population(controller, n, seed=1):
    return np.random.default_rng(seed).uniform(-1, 1, (n, controller.n_params))


def test_batch_layout_policies_are_independent_and_trials_start_at_their_poses():
    task, controller = obstacle_avoidance()
    assert controller.n_inputs == 3
    pop = population(controller, 4)
    controller.load(pop)
    first = task.run(controller, np.random.default_rng(0))
    assert first["fitness"].shape == (4,) and first["score"].shape == (4, 2)
    np.testing.assert_allclose(first["fitness"], (first["score"] + first["zones"]).sum(axis=1))
    other = pop.copy()
    other[[0, 2, 3]] = population(controller, 3, seed=7)
    controller.load(other)
    second = task.run(controller, np.random.default_rng(0))
    assert second["fitness"][1] == first["fitness"][1]
    assert (controller.params == other).all()  # the P rows are loaded back
    world = task.world(8)
    controller.load(pop)
    task.run(controller, np.random.default_rng(0), trace=3)  # policy 1, trial 1
    listed = world.arena.start_poses
    starts = task.start_poses(world, np.random.default_rng(0))
    np.testing.assert_allclose(starts[:, 0], listed[:2])
    trace = task.diagnostics(controller, np.random.default_rng(0), episode=3)
    np.testing.assert_allclose(trace["trajectory"][0, 0], listed[1])
    trace = task.diagnostics(controller, np.random.default_rng(0), episode=2)
    np.testing.assert_allclose(trace["trajectory"][0, 0], listed[0])


def test_evaluate_is_deterministic_for_a_generator():
    task, controller = obstacle_avoidance()
    controller.load(population(controller, 3))
    a = task.evaluate(controller, np.random.default_rng(5))
    b = task.evaluate(controller, np.random.default_rng(5))
    assert (a == b).all() and np.all(np.isfinite(a)) and (a >= 0).all() and (a <= 2 * 4).all()


# ----------------------------------------------------------------------------------------- the CLI
def run_cli(args, cwd, **kwargs):
    env = {**os.environ, "EMBODIED_NO_PROGRESS": "1"}
    return subprocess.run([*EMBODIED, *args], cwd=cwd, env=env, capture_output=True, text=True, **kwargs)


def test_reduced_experiment_end_to_end(tmp_path):
    out = tmp_path / "run"
    done = run_cli([*REDUCED, "runner.figure=true", f"hydra.run.dir={out}"], cwd=tmp_path, timeout=120)
    assert done.returncode == 0, done.stderr
    import json

    metrics = json.loads((out / "metrics.json").read_text())
    for key in ("runs", "runs_successful", "fitness_best_mean", "fitness_best", "test_fitness"):
        assert key in metrics
    assert metrics["runs"] == 2 and len(metrics["fitness_best"]) == 2
    for f in (
        "run0/best_params.npy",
        "run1/best_params.npy",
        "figures/fitness.png",
        "table.md",
        "timings.json",
        "checkpoints/run0.npz",
    ):
        assert (out / f).is_file(), f
    assert np.load(out / "run0/best_params.npy").shape == (32,)  # 5 units x (3 centre + width + 2 weights) + 2 biases
    assert "seconds" not in json.dumps(metrics)
    crash_free = sum(all(c == 0 for c in trials) for trials in metrics["test_crash_steps"])
    assert metrics["test_runs_crash_free"] == crash_free
    table = (out / "table.md").read_text()
    assert f"| {crash_free} / 2 | {metrics['test_runs_successful']} / 2 |" in table
    assert '"behaved in a consistent manner' in table  # the thesis on the test maze: reference.test_note
    assert "In the test maze the same network, one episode (100 steps), applies " in table  # its rules
    # the saved best scored again, in the training maze and the test maze, without learning
    scored = run_cli(
        [*REDUCED, f"runner.evaluate={out}/run0/best_params.npy", f"hydra.run.dir={tmp_path}/scored"],
        cwd=tmp_path,
        timeout=120,
    )
    assert scored.returncode == 0, scored.stderr
    again = json.loads((tmp_path / "scored" / "metrics.json").read_text())
    assert again["policies"] == 1 and again["test_arena"] == "epuck_test_maze" and len(again["test_fitness"]) == 1
    assert 0 <= again["fitness"][0] <= 8 and not (tmp_path / "scored" / "checkpoints").exists()
    (tmp_path / "short.npy").write_bytes(b"not numpy")
    broken = run_cli(
        [*REDUCED, f"runner.evaluate={tmp_path}/short.npy", f"hydra.run.dir={tmp_path}/broken"], cwd=tmp_path
    )
    assert (
        broken.returncode == 2 and "runner.evaluate" in broken.stderr and len(broken.stderr.strip().splitlines()) == 1
    )


def children(pid):
    """The live processes whose parent is ``pid`` (zombies excluded), from /proc."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            found.append(int(stat.parent.name))
    return found


def gone(pids, within=10.0):
    deadline = time.time() + within
    while time.time() < deadline:
        if not any(
            Path(f"/proc/{pid}").exists() and "State:\tZ" not in Path(f"/proc/{pid}/status").read_text()
            for pid in pids
            if Path(f"/proc/{pid}").exists()
        ):
            return True
        time.sleep(0.05)
    return False


def start_and_kill(args, out, sig):
    """The CLI run of ``args`` into ``out``, sent ``sig`` once run 0 has checkpointed; its worker pids and rc."""
    env = {**os.environ, "EMBODIED_NO_PROGRESS": "1"}
    proc = subprocess.Popen(
        [*EMBODIED, *args, f"hydra.run.dir={out}"],
        cwd=out.parent,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 60
    while not (out / "checkpoints" / "run0.npz").exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    killed = proc.poll() is None
    workers = children(proc.pid)
    proc.send_signal(sig) if killed else None
    rc = proc.wait()
    assert killed, "the run finished before it could be killed"
    return workers, rc


@pytest.mark.parametrize("workers", [pytest.param(1, marks=pytest.mark.campaign), 2])
def test_killed_run_resumed_into_its_folder_ends_as_an_uninterrupted_one(tmp_path, workers):
    """SIGKILL (no chance to clean up) in the middle of the runs, then the same command again; with two
    worker processes, the workers die with the run instead of writing on into the folder."""
    args = [a for a in REDUCED if not a.startswith(("learner.generations", "task.steps"))]
    args += ["learner.generations=100", "task.steps=200", "runner.test_world=null", f"runner.workers={workers}"]
    whole = tmp_path / "whole"
    assert run_cli([*args, "runner.workers=1", f"hydra.run.dir={whole}"], cwd=tmp_path, timeout=120).returncode == 0
    cut = tmp_path / "cut"
    pids, _ = start_and_kill(args, cut, signal.SIGKILL)
    assert len(pids) == (workers if workers > 1 else 0)
    assert gone(pids), "a worker outlived the killed run"
    assert not (cut / "metrics.json").exists()
    again = run_cli([*args, f"hydra.run.dir={cut}"], cwd=tmp_path, timeout=120)
    assert again.returncode == 0, again.stderr
    assert (cut / "metrics.json").read_bytes() == (whole / "metrics.json").read_bytes()


def test_ctrl_c_with_worker_processes_stops_them_and_is_recorded_as_interrupted(tmp_path):
    import json

    args = [a for a in REDUCED if not a.startswith("learner.generations")] + [
        "learner.generations=100",
        "runner.workers=2",
    ]
    out = tmp_path / "run"
    pids, rc = start_and_kill(args, out, signal.SIGINT)
    assert rc == 130 and len(pids) == 2 and gone(pids)
    assert json.loads((out / "status.json").read_text())["status"] == "INTERRUPTED"
    assert not (out / "metrics.json").exists()


def test_a_corrupt_checkpoint_is_one_line_and_exit_2(tmp_path):
    out = tmp_path / "run"
    bad = out / "checkpoints" / "run1.npz"
    bad.parent.mkdir(parents=True)
    bad.write_bytes(b"not a pickle")
    done = run_cli([*REDUCED, f"hydra.run.dir={out}"], cwd=tmp_path, timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "corrupt checkpoint" in lines[0] and str(bad) in lines[0], done.stderr
    assert bad.read_bytes() == b"not a pickle" and not (out / "checkpoints" / "run0.npz").exists()


@pytest.mark.slow
def test_the_evolved_e_puck_visits_every_zone_from_both_ends():
    """Thesis 1.4.1 on a reduced budget (population 50, 25 generations, the full 2 x 800 steps, the
    experiment's GA settings): the best controller of each of two GA runs, re-evaluated on fresh noise,
    drives through all 6 zone-trials (3 zones x 2 trials) with a fitness of at least 6 (Fig. 1.6's
    "successful walk", 600 on its scale), and the population's mean fitness has risen by at least 3
    (so the tour is learnt, not one lucky draw of the first generation). Not crashing once, the rest of
    the thesis' success, takes the remaining generations: see table.md of a full obstacle_avoidance_rbf run."""
    import yaml

    from plugins.learners.ga import GAConfig, GeneticAlgorithm

    option = yaml.safe_load((ROOT / "conf" / "learner" / "ga_obstacle_avoidance.yaml").read_text())
    settings = {
        **dataclasses.asdict(GAConfig()),
        "mutation_probability": option["mutation_probability"],
        "population": 50,
        "generations": 25,
    }
    task, controller = obstacle_avoidance(steps=800)
    for seed in (0, 1):
        result = GeneticAlgorithm(**settings).fit(task, controller, np.random.default_rng(seed))
        controller.load(result.best_params[None])
        check = task.run(controller, np.random.default_rng(100 + seed))
        assert (check["zones"] == 3).all() and check["fitness"][0] >= 6, (seed, check["zones"], check["fitness"])
        assert result.history[-1]["mean"] >= result.history[0]["mean"] + 3, (
            seed,
            result.history[0],
            result.history[-1],
        )


# --------------------------------------------------------------------------------- reselecting bests
class NoisyValue:
    """A task whose policy b scores its first parameter plus N(0, 0.01) noise: its true value is known;
    it succeeds where its second parameter is positive."""

    def evaluate(self, controller, rng):
        return self.run(controller, rng)["fitness"]

    def run(self, controller, rng):
        return {
            "fitness": controller.params[:, 0] + rng.normal(0.0, 0.01, len(controller.params)),
            "safe": controller.params[:, 1] > 0,
        }

    def success(self, result):
        return result["safe"]


class Rows:
    def load(self, params):
        self.params = np.asarray(params, float)


def test_reselection_picks_the_candidate_with_the_best_mean_over_fresh_trial_sets():
    from framework.interfaces import LearnResult
    from plugins.runners.evolve import Evolve, EvolveConfig, Reselect

    runner = Evolve(
        EvolveConfig(runs=1, checkpoint=False, workers=1, reselect=Reselect(candidates=2, trial_sets=3), figure=False)
    )
    # the best-ever scored 9 once (lucky) but is worth 0; the final population's two fittest by their
    # last (noisy) fitness are worth 1 and 3, and the one worth 5 had an unlucky last evaluation
    final = np.array([[1.0, 0.0], [5.0, 0.0], [3.0, 0.0], [0.0, 0.0]])
    result = LearnResult(
        best_params=np.array([0.0, 0.0]),
        best_fitness=9.0,
        history=[],
        final_population=final,
        final_fitness=np.array([4.0, -1.0, 2.0, 8.0]),
    )
    chosen, info = runner.reselect_best(NoisyValue(), Rows(), result, np.random.default_rng(0))
    # the fittest two by last fitness are rows 3 (a copy of the best-ever: dropped) and 0
    assert info["candidates"] == 2 and chosen.best_params.tolist() == [1.0, 0.0]
    assert info["chosen_mean"] == pytest.approx(1.0, abs=0.05) and info["best_ever_mean"] == pytest.approx(
        0.0, abs=0.05
    )
    assert chosen.best_fitness == 9.0 and result.best_params.tolist() == [0.0, 0.0]  # the training record is kept
    runner.reselect["candidates"] = 3
    chosen, info = runner.reselect_best(NoisyValue(), Rows(), result, np.random.default_rng(0))
    assert info["candidates"] == 3 and chosen.best_params.tolist() == [3.0, 0.0] and info["chosen"] == 2
    # by success: of the candidates that succeed (second parameter > 0), the fittest
    final[:, 1] = [1.0, 0.0, 1.0, 0.0]
    runner.reselect.update(candidates=4, by="success")
    chosen, info = runner.reselect_best(NoisyValue(), Rows(), result, np.random.default_rng(0))
    assert chosen.best_params.tolist() == [3.0, 1.0] and info["chosen_success"] == 1.0
    assert info["best_ever_success"] == 0.0 and info["chosen_mean"] == pytest.approx(3.0, abs=0.05)


def test_collective_homing_reselects_and_judges_success_over_several_trial_sets(tmp_path):
    import json

    out = tmp_path / "run"
    args = [
        "experiment=collective_homing",
        "learner.generations=2",
        "learner.population=6",
        "task.steps=40",
        "task.trials=3",
        "runner.figure=false",
        "runner.success_sets=3",
        f"hydra.run.dir={out}",
    ]
    done = run_cli(args, cwd=tmp_path, timeout=120)
    assert done.returncode == 0, done.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert len(metrics["success_rate"]) == 1 and metrics["success_rate"][0] in (0, 1 / 3, 2 / 3, 1)
    reselected = metrics["reselected"]
    assert 1 <= reselected["candidates"][0] <= 9 and 0 <= reselected["chosen"][0] < reselected["candidates"][0]
    assert reselected["chosen_success"][0] >= reselected["best_ever_success"][0]  # the experiment reselects by success
    table = (out / "table.md").read_text()
    assert "Each run's best controller is reselected" in table and "Over 3 fresh trial sets" in table
    bad = run_cli(
        [*args[:-1], "runner.reselect={candidates: 0, trial_sets: 5}", f"hydra.run.dir={tmp_path}/bad"], cwd=tmp_path
    )
    assert bad.returncode == 2 and "runner.reselect.candidates: must be >= 1, got 0" in bad.stderr


def test_a_second_run_into_a_folder_in_use_is_refused_and_the_first_is_untouched(tmp_path):
    args = [a for a in REDUCED if not a.startswith(("learner.", "task.steps"))]
    args += ["learner.generations=300", "learner.population=20", "task.steps=400"]  # long enough to overlap
    out = tmp_path / "run"
    env = {**os.environ, "EMBODIED_NO_PROGRESS": "1"}
    first = subprocess.Popen(
        [*EMBODIED, *args, f"hydra.run.dir={out}"],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 60
    while not (out / "checkpoints" / "run0.npz").exists() and first.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    second = run_cli([*args, f"hydra.run.dir={out}"], cwd=tmp_path, timeout=120)
    assert first.poll() is None, "the first run ended before the second started"
    assert second.returncode == 2 and "is in use by process" in second.stderr, second.stderr
    assert first.wait(timeout=120) == 0, first.stderr.read()
    assert (out / "metrics.json").is_file() and not (out / ".lock").exists()


@pytest.mark.parametrize(
    "node, message",
    [
        ({"plugin": "evolve", "runs": 0}, "runner.runs: must be >= 1, got 0 (runner 'evolve')"),
        ({"plugin": "evolve", "workers": 0}, "runner.workers: must be >= 1, got 0 (runner 'evolve')"),
        ({"plugin": "evolve", "success_sets": 0}, "runner.success_sets: must be >= 1, got 0 (runner 'evolve')"),
        (
            {"plugin": "evolve", "reselect": {"candidates": 0, "trial_sets": 5}},
            "runner.reselect.candidates: must be >= 1, got 0 (runner 'evolve')",
        ),
        (
            {"plugin": "evolve", "reselect": {"candidates": 2}},
            "runner.reselect.trial_sets: required parameter of runner 'evolve' has no value",
        ),
        (
            {"plugin": "evolve", "reselect": {"candidates": 2, "trial_sets": 1, "by": "luck"}},
            "runner.reselect.by: fitness or success, got 'luck' (runner 'evolve')",
        ),
        (
            {"plugin": "evolve", "learners": {}},
            "runner.learners: a mapping label -> node, e.g. {mlp5: {plugin: mlp, hidden: [5]}}; got {} (runner 'evolve')",
        ),
        ({"plugin": "q_learning", "starts": 0}, "runner.starts: must be >= 1, got 0 (runner 'q_learning')"),
        ({"plugin": "q_learning", "test_steps": 0}, "runner.test_steps: must be >= 1, got 0 (runner 'q_learning')"),
        ({"plugin": "simulate", "steps": -1}, "runner.steps: must be >= 0, got -1 (runner 'simulate')"),
        (
            {"plugin": "simulate", "policy": "shared"},
            "runner.policy: 'shared' is not one of per_episode, per_robot (runner 'simulate')",
        ),
    ],
)
def test_a_runner_value_out_of_range_is_refused_with_the_config_naming_the_key(node, message):
    """``resolve`` is what ``--cfg job`` runs: nothing is built, no folder exists."""
    with pytest.raises(ConfigError) as raised:
        resolve("runner", node, where="runner")
    assert str(raised.value) == message


def test_cfg_job_refuses_an_out_of_range_runner_value_in_one_line(tmp_path):
    result = run_cli(
        ["--cfg", "job", "experiment=obstacle_avoidance_rbf", "runner.workers=0", f"hydra.run.dir={tmp_path / 'run'}"],
        cwd=tmp_path,
    )
    assert result.returncode == 2 and result.stderr.strip() == (
        "error: runner.workers: must be >= 1, got 0 (runner 'evolve')"
    ), result
    assert not (tmp_path / "run").exists()


# ----------------------------------------------------------------------------- the thesis' definitions
def test_runs_successful_by_the_thesis_definition_beside_the_re_evaluated_count_and_no_test_without_zones():
    """Table 1.4 counts a run successful when its best network found the zone from every trial (best-ever
    fitness >= 4); the re-evaluated count is stricter and kept beside it; a test arena without a zone
    has no success to report (every zone test would pass)."""
    from framework.interfaces import LearnResult
    from plugins.runners.evolve import Evolve

    results = [LearnResult(best_params=np.zeros(2), best_fitness=f, history=[{}]) for f in (4.3, 3.9, 4.0)]
    zoneless = {"fitness": np.full(3, 0.2), "crash_steps": np.zeros((3, 4), int), "visited": np.zeros((3, 4, 0))}
    entry = {
        "results": results,
        "train": {"fitness": np.array([4.2, 3.1, 3.3]), "crash_steps": np.zeros((3, 4), int)},
        "success": np.array([True, False, False]),
        "test": zoneless,
        "evaluations": {},
    }
    m = Evolve.variant_metrics(entry, success_fitness=4.0)
    assert m["runs_successful_best_fitness"] == 2 and m["runs_successful"] == 1
    assert m["train_fitness_mean"] == pytest.approx(3.5333, abs=1e-3)
    assert "test_runs_successful" not in m and m["test_fitness_mean"] == pytest.approx(0.2)
    assert m["test_runs_crash_free"] == 3
    entry["test"] = {**zoneless, "crash_steps": np.array([[0, 0, 0, 0], [0, 2, 0, 0], [0, 0, 0, 0]])}
    assert Evolve.variant_metrics(entry)["test_runs_crash_free"] == 2
    assert "runs_successful_best_fitness" not in Evolve.variant_metrics(entry)


def test_agreement_counts_successes_by_the_thesis_definition_and_names_the_stricter_count():
    """Experiment 1: the thesis counts a run successful when it found a robot scoring 600 on Fig. 1.6
    (best-ever fitness >= success_fitness); the re-evaluation on fresh noise is our stricter test and
    is named beside it, not compared in its place. Without success_fitness the task's test is all there is."""
    from plugins.runners.evolve_report import agreement

    reference = {"runs_successful": 10}
    ours = {"": {"runs_successful": 8, "runs_successful_best_fitness": 10}}
    text = agreement(ours, reference, 10)
    assert "by its definition of success 10 of our 10 runs succeeded, matching the thesis' 10 of 10" in text
    assert "task's stricter test: 8 of 10" in text
    ours[""]["runs_successful_best_fitness"] = 9
    assert "9 of our 10 runs succeeded, below the thesis' 10 of 10" in agreement(ours, reference, 10)
    text = agreement({"": {"runs_successful": 8}}, reference, 10)
    assert "8 of our 10 runs succeeded by the task's test, below the thesis' 10 of 10" in text


def test_the_test_mazes_episode_is_measured_by_the_training_episodes_rules():
    """Thesis 1.4.1 on the test maze: "using the same rules". A rule is a (perceptions, command) pair
    of rules_in_use; the share counts the test episode's steps whose pair the training episode used."""
    from plugins.runners.rules import rules_in_use, rules_markdown, shared_rules

    # perception codes (0 NOWHERE, 1 FEEL, 2 VERYFAR), commands as fractions of the 500 limit
    train = rules_in_use(np.array([[0, 0, 0]] * 3 + [[1, 0, 0]]), np.array([[1, 1]] * 3 + [[1, 0.2]]), 500)
    test = rules_in_use(
        np.array([[0, 0, 0]] * 5 + [[1, 0, 0]] + [[2, 0, 0]] * 4),
        np.array([[1, 1]] * 5 + [[1, -1]] + [[0.2, 1]] * 4),  # [1, 0, 0] now with another command
        500,
    )
    share, shared, distinct = shared_rules(train, test)
    assert (shared, distinct) == (1, 3) and share == pytest.approx(0.5)
    text = rules_markdown([], train, tested=test)
    assert "one episode (10 steps), applies 1 of its 3 distinct rules from the training episode above, in 50 %" in text
    assert "In the test maze" not in rules_markdown([], train)


def test_agreement_is_judged_against_the_thesis_std_not_ours():
    from plugins.runners.evolve_report import agreement

    reference = {"fitness": {"a": {"mean": 4.0, "std": 0.1}, "b": {"mean": 4.0, "std": 0.1}}}
    ours = {  # a's mean is 0.5 off with a std of 1 of its own: it does not agree
        "a": {"mean": 4.5, "std": 1.0, "train_fitness_mean": 4.05},
        "b": {"mean": 4.05, "std": 0.0, "train_fitness_mean": 3.0},
    }
    text = agreement(ours, reference, 10)
    assert "within it for 1 of 2 variants (b)" in text and "thesis' standard deviation" in text
    assert "re-evaluated on fresh noise: within it for 1 of 2 variants (a)" in text
