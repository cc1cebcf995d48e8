"""``embodied report FOLDER``: one self-contained ``report.html`` for a run or a sweep.

Everything the page needs is inside it (plotly.js once, the data, the pictures as data URIs), so it
opens without a network. A run's report shows its status, overrides and config, its metrics, its
markdown tables rendered, every figure, the learning curves (``evolve``'s per-generation best, mean and
min of every run from its checkpoints; ``q_learning``'s episode lengths from ``episodes.npz``) and a
replay of each ``trajectories*.npz`` (``framework.trajectories``) over a time slider. A sweep's report
shows its jobs (a table sorted by clicking a column), the failed ones with their one-line errors, the
objective against each swept parameter, and Optuna's own plots of the sweep's study, rebuilt from its
jobs (``_optuna_study``).
"""

from __future__ import annotations

import base64
import html
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import OmegaConf

from framework import results, trajectories
from framework.curves import generation_histories
from framework.errors import UserError

FILE = "report.html"
REPLAY_FRAMES = 150  # slider positions of a trajectory replay
TRAIL_POINTS = 300  # points of a driven path drawn up to the slider's time
CURVE_BINS = 200  # episodes are averaged into at most this many points per run
PICTURES = {".png": "image/png", ".gif": "image/gif", ".svg": "image/svg+xml", ".jpg": "image/jpeg"}

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1200px; padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: .2em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: .6em 0; font-size: .9em; }
th, td { border: 1px solid #ccc; padding: .25em .5em; text-align: left; vertical-align: top; }
th { background: #f3f3f3; } table.sortable th { cursor: pointer; user-select: none; }
pre { background: #f7f7f7; padding: .6em; overflow: auto; max-height: 30em; font-size: .85em; }
img { max-width: 100%; border: 1px solid #eee; margin: .3em 0; } figure { margin: 1em 0; }
.FAILED, .INTERRUPTED, .MISSING { color: #b00; font-weight: bold; } .COMPLETED { color: #070; }
.note { color: #666; font-style: italic; } .wide { overflow-x: auto; }
"""

# Sorts a table.sortable by the clicked column: numbers (data-value) numerically, the rest as text.
_SORT_SCRIPT = """
document.querySelectorAll("table.sortable").forEach(function (table) {
  table.querySelectorAll("th").forEach(function (th, column) {
    th.addEventListener("click", function () {
      var body = table.tBodies[0], rows = Array.prototype.slice.call(body.rows);
      var ascending = th.dataset.order !== "ascending";
      table.querySelectorAll("th").forEach(function (other) { delete other.dataset.order; });
      th.dataset.order = ascending ? "ascending" : "descending";
      function key(row) {
        var cell = row.cells[column], value = cell.dataset.value;
        return value !== undefined && value !== "" ? parseFloat(value) : cell.textContent;
      }
      rows.sort(function (a, b) {
        var x = key(a), y = key(b), order = typeof x === typeof y ? (x < y ? -1 : x > y ? 1 : 0)
          : (typeof x === "number" ? -1 : 1);
        return ascending ? order : -order;
      });
      rows.forEach(function (row) { body.appendChild(row); });
    });
  });
});
"""


def write_report(folder: str | Path) -> Path:
    """``report.html`` in ``folder`` (a run's or a sweep's), written atomically; its path."""
    folder = Path(folder)
    if (folder / "multirun.yaml").is_file():
        title, body = _sweep(folder)
    elif (folder / ".hydra" / "config.yaml").is_file() or (folder / "status.json").is_file():
        title, body = _run(folder)
    else:
        raise UserError(
            f"{folder} is neither a sweep folder (no multirun.yaml) nor a run folder (no .hydra/config.yaml)"
        )
    return results.atomic_write_text(folder / FILE, _page(title, body))


def _page(title: str, body: list[str]) -> str:
    from plotly.offline import get_plotlyjs

    return "\n".join(
        [
            "<!DOCTYPE html>",
            '<html lang="en"><head><meta charset="utf-8">',
            f"<title>{html.escape(title)}</title>",
            f"<style>{_STYLE}</style>",
            f"<script>{get_plotlyjs()}</script>",
            "</head><body>",
            f"<h1>{html.escape(title)}</h1>",
            *body,
            f"<script>{_SORT_SCRIPT}</script>",
            "</body></html>",
        ]
    )


# ------------------------------------------------------------------------------------------------ pieces
def _plot(fig, div_id: str) -> str:
    return fig.to_html(
        full_html=False, include_plotlyjs=False, div_id=div_id, auto_play=False, config={"responsive": True}
    )


def _pre(text: str) -> str:
    return f"<pre>{html.escape(text)}</pre>"


def _scalar(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _numeric(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return None
    return float(value)


def _cell(value: Any) -> str:
    number = _numeric(value)
    shown = html.escape(_scalar(value))
    return f'<td data-value="{number!r}">{shown}</td>' if number is not None else f"<td>{shown}</td>"


def _table(header: list[str], rows: list[list[Any]], sortable: bool = False, table_id: str = "") -> str:
    attrs = (' class="sortable"' if sortable else "") + (f' id="{table_id}"' if table_id else "")
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(_cell(v) for v in row) + "</tr>" for row in rows)
    return f"<table{attrs}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _markdown(text: str) -> str:
    from markdown_it import MarkdownIt

    return MarkdownIt("commonmark", {"html": False}).enable("table").render(text)


def _picture(path: Path, folder: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    name = str(path.relative_to(folder))
    alt = html.escape(f"{name}: {_in_words(path)}".rstrip(": "), quote=True)
    return (
        f'<figure><img alt="{alt}" src="data:{PICTURES[path.suffix.lower()]};base64,{data}">'
        f"<figcaption>{html.escape(name)}</figcaption></figure>"
    )


def _in_words(path: Path) -> str:
    """A picture's titles and legend entries (what ``save_figure`` kept of it), for its alt text."""
    words = results.read_figure_text(path) if path.suffix.lower() == ".png" else None
    if not words:
        return ""
    parts = [words["title"], *words["legend"]]
    for ax in words["axes"]:
        parts += [ax["title"], *ax["legend"], ax["ylabel"] if ax["colorbar"] else ""]
    return "; ".join(p for p in parts if p)


def _figures(folder: Path, skip: set[str] = frozenset()) -> list[str]:
    """Every picture under ``folder`` (not in hidden folders nor in the top-level folders ``skip``), less
    a screenshot of the report itself (``report.png`` beside it)."""
    pictures = sorted(
        p
        for p in folder.rglob("*")
        if p.suffix.lower() in PICTURES
        and p.is_file()
        and p.relative_to(folder).parts[0] not in {*skip, f"{Path(FILE).stem}{p.suffix}"}
        and not any(part.startswith(".") for part in p.relative_to(folder).parts)
    )
    if not pictures:
        return []
    return ['<h2>Figures</h2><div id="figures">' + "".join(_picture(p, folder) for p in pictures) + "</div>"]


def _flat(metrics: Any, prefix: str = "") -> list[tuple[str, Any]]:
    """Dotted keys of every value; lists shortened to their first entries."""
    if isinstance(metrics, dict):
        return [item for k, v in metrics.items() for item in _flat(v, f"{prefix}{k}.")]
    if isinstance(metrics, list):
        shown = ", ".join(_scalar(v) for v in metrics[:8]) + (
            f", ... ({len(metrics)} values)" if len(metrics) > 8 else ""
        )
        return [(prefix.rstrip("."), f"[{shown}]")]
    return [(prefix.rstrip("."), metrics)]


# ------------------------------------------------------------------------------------------------ a run
def _run(folder: Path) -> tuple[str, list[str]]:
    status = results.read_json(folder / "status.json", {})
    manifest = results.read_json(folder / "manifest.json", {})
    metrics = results.read_json(folder / "metrics.json", {})
    config = folder / ".hydra" / "config.yaml"
    overrides = folder / ".hydra" / "overrides.yaml"
    state = status.get("status", "unknown")
    body = [
        f'<p>Status: <span class="{html.escape(state)}" id="status">{html.escape(state)}</span>'
        + (f" after {status['seconds']:.1f} s" if isinstance(status.get("seconds"), (int, float)) else "")
        + f" &middot; folder <code>{html.escape(str(folder.resolve()))}</code>"
        + (f" &middot; seed {manifest['seed']}" if "seed" in manifest else "")
        + (f" &middot; git {html.escape(str(manifest['git_revision']))}" if manifest.get("git_revision") else "")
        + "</p>"
    ]
    if status.get("error"):
        body.append(f"<p>Error: <code>{html.escape(str(status['error']).splitlines()[0])}</code></p>")
    if overrides.is_file():
        given = [str(o) for o in OmegaConf.load(overrides)]
        body.append("<h2>Overrides</h2>" + _pre(" ".join(given) or "(none)"))
    if metrics:
        body.append('<h2>Metrics</h2><div id="metrics">' + _table(["metric", "value"], _flat(metrics)) + "</div>")
    for md in sorted(folder.glob("*.md"), key=lambda p: (p.name != "table.md", p.name)):
        body.append(f"<h2>{html.escape(md.name)}</h2>" + _markdown(md.read_text()))
    curves = _learning_curves(folder)
    if curves:
        body.append('<h2>Learning curves</h2><div id="curves">' + "".join(curves) + "</div>")
    replays = [
        _plot(_replay_figure(trajectories.read(path)), f"replay-{i}")
        for i, path in enumerate(sorted(folder.glob("trajectories*.npz")))
    ]
    if replays:
        body.append('<h2>Trajectories</h2><div id="trajectories">' + "".join(replays) + "</div>")
    body += _figures(folder)
    if config.is_file():
        body.append("<h2>Config</h2>" + _pre(config.read_text()))
    name = manifest.get("experiment") or folder.name
    return f"Run {name}: {folder.name}", body


def _learning_curves(folder: Path) -> list[str]:
    import plotly.graph_objects as go

    figures = []
    for variant, runs in generation_histories(folder).items():
        fig = go.Figure()
        for r, (run, history) in enumerate(runs):
            x = [h["generation"] for h in history]
            for key, dash in (("best", "solid"), ("mean", "dash"), ("min", "dot")):
                fig.add_trace(
                    go.Scatter(
                        x=x,
                        y=[h[key] for h in history],
                        mode="lines",
                        name=f"{run} {key}",
                        legendgroup=run,
                        line={"dash": dash, "color": _colour(r)},
                    )
                )
        title = f"{variant + ': ' if variant else ''}fitness per generation ({len(runs)} runs: best, mean, min)"
        fig.update_layout(title=title, xaxis_title="generation", yaxis_title="fitness", height=420)
        figures.append(_plot(fig, f"curves-{len(figures)}"))
    episodes = folder / "episodes.npz"
    if episodes.is_file():
        with np.load(episodes, allow_pickle=False) as archive:
            lengths = archive["lengths"]
        bins = np.array_split(np.arange(lengths.shape[1]), min(CURVE_BINS, lengths.shape[1]))
        x = [int(b[-1]) + 1 for b in bins]
        per_bin = np.stack([lengths[:, b].mean(axis=1) for b in bins], axis=1)  # [runs, bins]
        fig = go.Figure()
        for key, values, width in (
            ("best run", per_bin.max(axis=0), 2),
            ("mean of runs", per_bin.mean(axis=0), 3),
            ("worst run", per_bin.min(axis=0), 2),
        ):
            fig.add_trace(go.Scatter(x=x, y=values, mode="lines", name=key, line={"width": width}))
        for r, values in enumerate(per_bin):
            fig.add_trace(
                go.Scatter(
                    x=x, y=values, mode="lines", name=f"run {r}", line={"width": 0.6}, opacity=0.4, visible="legendonly"
                )
            )
        fig.update_layout(
            title=f"training episode length ({lengths.shape[0]} runs, mean over every {len(bins[0])} episodes)",
            xaxis_title="episode",
            yaxis_title="steps per episode",
            height=420,
        )
        figures.append(_plot(fig, f"curves-{len(figures)}"))
    return figures


def _colour(i: int) -> str:
    from plotly.colors import qualitative

    return qualitative.Plotly[i % len(qualitative.Plotly)]


def _replay_figure(data: trajectories.Trajectories):
    """The arena as the background, each robot's whole path faint, and over a slider (and a play button)
    the path driven so far and the robot where it is at that time."""
    import plotly.graph_objects as go

    x0, y0, x1, y1 = data.extent
    steps = np.unique(np.linspace(0, data.steps - 1, min(REPLAY_FRAMES, data.steps)).round().astype(int))
    trail = np.unique(np.linspace(0, data.steps - 1, min(TRAIL_POINTS, data.steps)).round().astype(int))
    paths = [
        (f"{label}, robot {r}" if poses.shape[1] > 1 else label, poses[:, r])
        for label, poses in data.tracks.items()
        for r in range(poses.shape[1])
    ]
    fig = go.Figure()
    for i, (name, poses) in enumerate(paths):
        fig.add_trace(
            go.Scatter(
                x=poses[:, 0],
                y=poses[:, 1],
                mode="lines",
                name=f"{name}: whole path",
                opacity=0.25,
                line={"color": _colour(i), "width": 1},
                hoverinfo="skip",
            )
        )
    symbols = ("circle", "square", "diamond", "cross", "triangle-up", "star")
    for m, (label, xy) in enumerate(data.markers.items()):
        fig.add_trace(
            go.Scatter(
                x=xy[:, 0],
                y=xy[:, 1],
                mode="markers",
                name=label,
                marker={"symbol": symbols[m % len(symbols)], "size": 9, "line": {"width": 1, "color": "black"}},
            )
        )
    moving = len(fig.data)

    def at(t: int) -> list:
        """The moving traces at step ``t``: per robot the path driven so far, then the robot, heading-up."""
        shown = trail[trail <= t]
        traces = []
        for i, (name, poses) in enumerate(paths):
            traces.append(
                go.Scatter(
                    x=poses[shown, 0],
                    y=poses[shown, 1],
                    mode="lines",
                    name=f"{name}: driven",
                    line={"color": _colour(i), "width": 2},
                )
            )
            traces.append(
                go.Scatter(
                    x=[poses[t, 0]],
                    y=[poses[t, 1]],
                    mode="markers",
                    name=f"{name}: robot",
                    marker={
                        "symbol": "triangle-up",
                        "size": 16,
                        "color": _colour(i),
                        "angle": 90 - math.degrees(poses[t, 2]),
                        "line": {"width": 1, "color": "black"},
                    },
                )
            )
        return traces

    fig.add_traces(at(int(steps[0])))
    indices = list(range(moving, len(fig.data)))
    fig.frames = [go.Frame(name=str(t), data=at(int(t)), traces=indices) for t in steps]
    animate = {"mode": "immediate", "frame": {"duration": 0, "redraw": False}, "transition": {"duration": 0}}
    fig.update_layout(
        title=f"{data.title} ({data.steps} steps of {data.dt:g} s)",
        images=[
            {
                "source": "data:image/png;base64," + base64.b64encode(data.background).decode(),
                "xref": "x",
                "yref": "y",
                "x": x0,
                "y": y1,
                "sizex": x1 - x0,
                "sizey": y1 - y0,
                "sizing": "stretch",
                "layer": "below",
            }
        ],
        xaxis={"range": [x0, x1], "title": "x (m)", "showgrid": False, "constrain": "domain"},
        yaxis={"range": [y0, y1], "title": "y (m)", "showgrid": False, "scaleanchor": "x", "constrain": "domain"},
        height=max(450, min(900, int(800 * (y1 - y0) / max(x1 - x0, 1e-9)))),
        plot_bgcolor="white",
        sliders=[
            {
                "active": 0,
                "currentvalue": {"prefix": "time: "},
                "x": 0.1,
                "len": 0.9,
                "y": 0,
                "pad": {"t": 50, "b": 10},
                "steps": [
                    {"method": "animate", "label": f"{t * data.dt:.1f} s", "args": [[str(t)], animate]} for t in steps
                ],
            }
        ],
        updatemenus=[
            {
                "type": "buttons",
                "showactive": False,
                "direction": "left",
                "x": 0.1,
                "y": 0,
                "xanchor": "right",
                "yanchor": "top",
                "pad": {"t": 60, "r": 10},
                "buttons": [
                    {
                        "label": "play",
                        "method": "animate",
                        "args": [None, {**animate, "frame": {"duration": 60, "redraw": False}, "fromcurrent": True}],
                    },
                    {"label": "pause", "method": "animate", "args": [[None], animate]},
                ],
            }
        ],
    )
    return fig


# ------------------------------------------------------------------------------------------------ a sweep
def _sweep(folder: Path) -> tuple[str, list[str]]:
    from framework.pipeline import COMPLETED
    from framework.sweep import best_job, collect_rows

    rows = collect_rows(folder)
    swept = sorted(
        k for k in {k for r in rows for k in r["overrides"]} if len({r["overrides"].get(k) for r in rows}) > 1
    )
    metric_keys = sorted({k for r in rows for k, v in r["metrics"].items() if isinstance(v, (int, float, str, bool))})
    done = sum(r["status"] == COMPLETED for r in rows)
    best = best_job(folder, rows)
    body = [
        f"<p>{done} of {len(rows)} jobs completed &middot; folder <code>{html.escape(str(folder.resolve()))}</code></p>"
    ]
    if best is not None:
        objective, row = best
        body.append(
            f"<p>Best {html.escape(objective)}: {_scalar(row['metrics'][objective])} (job {row['job']}: "
            f"<code>{html.escape(' '.join(row['override_list']))}</code>)</p>"
        )
    table_rows = [
        [
            r["job"],
            r["status"],
            *(r["overrides"].get(k, "") for k in swept),
            *(r["metrics"].get(k, "") for k in metric_keys),
        ]
        for r in rows
    ]
    body.append(
        '<h2>Jobs</h2><p class="note">Click a column\'s title to sort by it.</p>'
        + '<div class="wide">'
        + _table(["job", "status", *swept, *metric_keys], table_rows, sortable=True, table_id="jobs")
        + "</div>"
    )
    failed = [r for r in rows if r["status"] != COMPLETED]
    if failed:
        body.append(
            '<h2>Jobs that did not complete</h2><ul id="failed">'
            + "".join(
                f'<li>job {r["job"]} <span class="{r["status"]}">{r["status"]}</span>: '
                f"<code>{html.escape(str(r['error']).splitlines()[0] if r['error'] else 'no error recorded')}</code></li>"
                for r in failed
            )
            + "</ul>"
        )
    if best is not None:
        plots = [_plot(_objective_figure(rows, key, best[0]), f"objective-{i}") for i, key in enumerate(swept)]
        if plots:
            body.append(
                f'<h2>{html.escape(best[0])} against each swept parameter</h2><div id="objective">'
                + "".join(plots)
                + "</div>"
            )
    study = _optuna_study(folder, rows, best[0]) if best is not None else None
    if study is not None:
        body += _optuna_plots(study)
    reports = [r for r in rows if (r["dir"] / FILE).is_file()]
    if reports:
        body.append(
            "<h2>Job reports</h2><ul>"
            + "".join(f'<li><a href="{r["dir"].name}/{FILE}">job {r["job"]}</a></li>' for r in reports)
            + "</ul>"
        )
    for md in sorted(folder.glob("*.md")):
        if md.name != "summary.md":  # its table is the jobs table above
            body.append(f"<h2>{html.escape(md.name)}</h2>" + _markdown(md.read_text()))
    body += _figures(folder, skip={r["dir"].name for r in rows})  # the runner's own, across jobs
    multirun = folder / "multirun.yaml"
    overrides = OmegaConf.select(OmegaConf.load(multirun), "hydra.overrides.task", default=[]) or []
    body.append("<h2>Sweep overrides</h2>" + _pre(" ".join(str(o) for o in overrides) or "(none)"))
    return f"Sweep {folder.name}", body


def _objective_figure(rows: list[dict[str, Any]], key: str, objective: str):
    import plotly.graph_objects as go

    from framework.pipeline import COMPLETED

    points = [r for r in rows if r["status"] == COMPLETED and _numeric(r["metrics"].get(objective)) is not None]
    values = [r["overrides"].get(key, "") for r in points]
    try:
        x: list[Any] = [float(v) for v in values]
    except ValueError:
        x = [str(v) for v in values]
    fig = go.Figure(
        go.Scatter(
            x=x,
            y=[r["metrics"][objective] for r in points],
            mode="markers",
            text=[f"job {r['job']}" for r in points],
            marker={"size": 10},
        )
    )
    fig.update_layout(title=f"{objective} against {key}", xaxis_title=key, yaxis_title=objective, height=380)
    return fig


def _optuna_study(folder: Path, rows: list[dict[str, Any]], objective: str):
    """The sweep's Optuna study rebuilt from its jobs (the sweeper keeps it in memory, and Optuna 2.10,
    which hydra-optuna-sweeper needs, cannot store one in SQLite under SQLAlchemy 2): a trial per job,
    its parameters from the job's overrides in the sweeper's own search space, the objective its value,
    a job that did not complete a failed trial. None for a sweep that did not run Optuna."""
    import optuna

    from framework.hydra_private import optuna_search_space
    from framework.pipeline import COMPLETED

    sweeper = OmegaConf.load(folder / "multirun.yaml").hydra
    arguments = [str(o) for o in sweeper.overrides.task]
    sweeper = sweeper.sweeper
    if "optuna" not in str(sweeper.get("_target_", "")).lower() or not isinstance(sweeper.get("direction"), str):
        return None
    given = {a.split("=", 1)[0].lstrip("+~") for a in arguments}
    arguments += [f"{k}={v}" for k, v in (sweeper.get("params") or {}).items() if k not in given]
    space = optuna_search_space(arguments)
    verbosity = optuna.logging.get_verbosity()
    optuna.logging.set_verbosity(optuna.logging.WARNING)  # no "A new study created in memory" line
    try:
        study = optuna.create_study(study_name=folder.name, direction=str(sweeper.direction))
    finally:
        optuna.logging.set_verbosity(verbosity)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)  # add_trial, create_trial
        for row in rows:
            params = {k: _external(row["overrides"][k], space[k]) for k in space if k in row["overrides"]}
            value = _numeric(row["metrics"].get(objective)) if row["status"] == COMPLETED else None
            study.add_trial(
                optuna.trial.create_trial(
                    params=params,
                    distributions={k: space[k] for k in params},
                    value=value,
                    state=optuna.trial.TrialState.COMPLETE if value is not None else optuna.trial.TrialState.FAIL,
                )
            )
    return study


def _external(text: str, distribution) -> Any:
    """An override's value as the distribution's own: a choice by its text, else the number."""
    import optuna

    if isinstance(distribution, optuna.distributions.CategoricalDistribution):
        return next(c for c in distribution.choices if str(c) == text)
    integer = (optuna.distributions.IntUniformDistribution, optuna.distributions.IntLogUniformDistribution)
    return int(float(text)) if isinstance(distribution, integer) else float(text)


def _optuna_plots(study) -> list[str]:
    """Optuna's own plots of ``study``; a plot Optuna refuses (too few trials, a missing optional
    package) is named with its reason instead."""
    import optuna.visualization as vis

    out = [f'<h2>Optuna: the study of {len(study.trials)} trials</h2><div id="optuna">']
    plots = [vis.plot_optimization_history, vis.plot_slice, vis.plot_parallel_coordinate, vis.plot_param_importances]
    if len({name for trial in study.trials for name in trial.params}) > 1:  # a contour needs two parameters
        plots.insert(3, vis.plot_contour)
    for i, plot in enumerate(plots):
        try:
            out.append(_plot(plot(study), f"optuna-{i}"))
        except Exception as error:  # noqa: BLE001 - one plot Optuna cannot draw leaves the others
            reason = str(error).splitlines()[0] if str(error) else type(error).__name__
            out.append(f'<p class="note">{plot.__name__}: {html.escape(reason)}</p>')
    return out + ["</div>"]
