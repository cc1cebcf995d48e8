"""Thesis 1.4.1's reading of an evolved controller as rules over Table 1.1's perceptions.

- ``unit_rules`` (Table 1.2): each RBF unit's centre rounded to the nearest perception per input, its
  width, and its output weights as motor commands rounded to the nearest allowed level: "the original
  RBF network parameters after discretization". As the thesis says, the units act together (the
  network sums the Gaussians), so a unit is a rule only loosely.
- ``rules_in_use`` (Appendix 2): the (perceptions -> command sent) pairs of one real episode, counted,
  most frequent first.
- ``shared_rules``: how much of another episode (the test maze's) those rules cover, the measurable
  part of the thesis' "it behaved in a consistent manner, using the same rules".

Both apply to a controller that sees perceptions (``Perception`` then ``Pairing`` in the task's
``preprocess``: left, front, right); ``rules_markdown`` puts ours beside the thesis' tables.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from plugins.sensors.preprocess import PERCEPTIONS

# Thesis Table 1.2: (left, front, right), width, (motor left, motor right).
TABLE_1_2 = [
    (("VERYNEAR", "NEAR", "VERYFAR"), 1.56, (500, -100)),
    (("FEEL", "NOWHERE", "NOWHERE"), 1.93, (-500, 500)),
    (("NEAR", "NEAR", "NOWHERE"), 0.75, (500, -500)),
    (("FEEL", "NOWHERE", "NEAR"), 0.29, (500, -500)),
    (("VERYFAR", "NOWHERE", "NOWHERE"), 0.16, (500, 500)),
]
# Thesis Appendix 2, its nine most frequent rules of 800 steps: count, (left, front, right), (motor left, right).
APPENDIX_2_TOP = [
    (250, ("FEEL", "NOWHERE", "NOWHERE"), (500, 500)),
    (172, ("NOWHERE", "NOWHERE", "NOWHERE"), (100, 500)),
    (105, ("VERYFAR", "NOWHERE", "NOWHERE"), (500, 500)),
    (98, ("FEEL", "NOWHERE", "FEEL"), (500, 500)),
    (68, ("NOWHERE", "NOWHERE", "FEEL"), (100, 500)),
    (67, ("FAR", "NOWHERE", "NOWHERE"), (500, 300)),
    (60, ("FEEL", "FEEL", "NOWHERE"), (500, 300)),
    (51, ("NEAR", "NOWHERE", "NOWHERE"), (500, 100)),
    (20, ("VERYFAR", "FEEL", "NOWHERE"), (500, 300)),
]


def perception_names(codes: np.ndarray) -> tuple[str, ...]:
    """Perception codes (floats, 0..6) -> their names, each rounded to the nearest code."""
    index = np.clip(np.rint(np.asarray(codes, np.float64)), 0, len(PERCEPTIONS) - 1).astype(int)
    return tuple(PERCEPTIONS[i] for i in index)


def nearest_level(values: np.ndarray, levels: np.ndarray) -> tuple[int, ...]:
    levels = np.asarray(levels, np.float64)
    values = np.asarray(values, np.float64)
    return tuple(int(levels[np.argmin(np.abs(levels - v))]) for v in values)


def unit_rules(
    controller, row: int, limit: float, levels: np.ndarray
) -> list[tuple[tuple[str, ...], float, tuple[int, ...]]]:
    """Table 1.2 for policy ``row`` of an RBF controller: ``[(perceptions, width, motor levels)]`` per unit,
    widest first (the thesis' order is not explained; the widest units cover most of the input space)."""
    centres = np.asarray(controller.centres[row]) * controller.input_scale
    widths = np.abs(np.asarray(controller.widths[row])) * controller.input_scale
    weights = np.asarray(controller.weights[row]) * limit
    rows = [(perception_names(c), float(w), nearest_level(m, levels)) for c, w, m in zip(centres, widths, weights)]
    return sorted(rows, key=lambda r: -r[1])


def rules_in_use(
    inputs: np.ndarray, commands: np.ndarray, limit: float
) -> list[tuple[int, tuple[str, ...], tuple[int, ...]]]:
    """Appendix 2 from one episode's controller ``inputs[T, 3]`` (perception codes) and ``commands[T, 2]``
    sent (fractions of the maximum): ``[(count, perceptions, motor command)]``, most frequent first."""
    counts = Counter(
        (perception_names(x), tuple(int(round(v)) for v in np.asarray(c) * limit)) for x, c in zip(inputs, commands)
    )
    return [(n, state, command) for (state, command), n in counts.most_common()]


def shared_rules(used, other) -> tuple[float, int, int]:
    """``(share of other's steps, its rules among used, its distinct rules)``: how much of another
    episode's ``rules_in_use`` applies a rule that ``used`` holds."""
    known = {(state, command) for _, state, command in used}
    steps = sum(n for n, _, _ in other)
    shared = [n for n, state, command in other if (state, command) in known]
    return (sum(shared) / steps if steps else 0.0), len(shared), len(other)


def rules_markdown(units, used, top: int = 9, tested=None) -> str:
    lines = [
        "## Rules (thesis 1.4.1)",
        "",
        "Table 1.2: run 0's best RBF network, each unit discretised (ours), then the thesis' units:",
        "",
        "| | left | front | right | width | motor left | motor right |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [f"| ours | {' | '.join(p)} | {w:.2f} | {m[0]} | {m[1]} |" for p, w, m in units]
    lines += [f"| thesis | {' | '.join(p)} | {w:.2f} | {m[0]} | {m[1]} |" for p, w, m in TABLE_1_2]
    steps = sum(n for n, _, _ in used)
    lines += [
        "",
        f"Appendix 2: the {top} most frequent rules of one episode in the training maze ({steps} steps; "
        "ours, then the thesis'):",
        "",
        "| | count | left | front | right | motor left | motor right |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [f"| ours | {n} | {' | '.join(p)} | {m[0]} | {m[1]} |" for n, p, m in used[:top]]
    lines += [f"| thesis | {n} | {' | '.join(p)} | {m[0]} | {m[1]} |" for n, p, m in APPENDIX_2_TOP]
    if tested:
        share, shared, distinct = shared_rules(used, tested)
        lines += [
            "",
            f"In the test maze the same network, one episode ({sum(n for n, _, _ in tested)} steps), applies "
            f"{shared} of its {distinct} distinct rules from the training episode above, in {100 * share:.0f} % "
            'of its steps (the thesis: it "behaved in a consistent manner, using the same rules").',
        ]
    lines += [
        "",
        "The thesis' text gives the motor levels as [-500, -100, 200, 300, 500] (ours); its Appendix 2 and "
        "Table 1.3 also show 100.",
        "",
    ]
    return "\n".join(lines)
