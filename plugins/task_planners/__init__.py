"""Task planners for the waste-collection routing task (thesis chapter 3); their runners are in
``plugins.runners.routing``."""

from framework.hookspecs import hookimpl


@hookimpl
def register_components(register):
    from plugins.task_planners import (
        cpsat_automaton,
        cpsat_circuit,
        cpsat_flow,
        dp,
        greedy,
        hybrid,
        lns,
        minizinc_models,
    )

    register("task_planner", "greedy", greedy.GreedyPlanner, greedy.GreedyConfig)
    register("task_planner", "dp", dp.DpPlanner, dp.DpConfig)
    register("task_planner", "cpsat_flow", cpsat_flow.FlowPlanner, cpsat_flow.FlowConfig)
    register("task_planner", "cpsat_automaton", cpsat_automaton.AutomatonPlanner, cpsat_automaton.AutomatonConfig)
    register("task_planner", "cpsat_circuit", cpsat_circuit.CircuitPlanner, cpsat_circuit.CircuitConfig)
    register("task_planner", "hybrid", hybrid.HybridPlanner, hybrid.HybridConfig)
    register("task_planner", "minizinc_flow", minizinc_models.MiniZincFlowPlanner, minizinc_models.MiniZincConfig)
    register(
        "task_planner", "minizinc_automaton", minizinc_models.MiniZincAutomatonPlanner, minizinc_models.MiniZincConfig
    )
    register("task_planner", "lns", lns.LnsPlanner, lns.LnsConfig)
