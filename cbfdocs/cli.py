"""The command line: ``cbfdocs list``, ``cbfdocs run DEMO`` and ``cbfdocs play DEMO``.

Bad input (unknown demo or key, a value out of range) prints one line naming it and the
valid range, and exits with code 2; never a traceback. A defect (a result correct code cannot
produce, such as a non-finite state) prints one line saying where it arose and how to
reproduce it, and exits with code 1.
"""

from __future__ import annotations

import argparse
import csv as csv_module
import json
import math
import os
import shlex
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from ._qp_kernel import compiled_cache_present
from .errors import CbfdocsError, DefectError, InvalidParameterError
from .params import (
    apply_overrides,
    changed_settings,
    config_to_dict,
    describe,
    preset_notes,
)
from .scenarios import DEMOS, get_demo
from .sim import ProgressLine, Trajectory, simulate

__all__ = [
    "check_output_path",
    "main",
    "run_command",
    "run_config",
    "run_demo",
    "strict_json_values",
    "write_csv",
]


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"cbfdocs: error: {message} (see 'cbfdocs --help')\n")


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="cbfdocs", description="Control Barrier Function demos.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    lister = sub.add_parser("list", help="list the demos and their parameters")
    lister.add_argument("demo", nargs="?", help="show the parameters of one demo")
    for name, text in (
        ("run", "run a demo and report its metrics"),
        ("play", "open the interactive window"),
    ):
        cmd = sub.add_parser(name, help=text)
        cmd.add_argument("demo", help="demo name (see 'cbfdocs list')")
        cmd.add_argument(
            "--set",
            dest="overrides",
            action="append",
            default=[],
            metavar="KEY=VALUE",
            help="set a parameter (repeat for more)",
        )
        if name == "run":
            cmd.add_argument(
                "--steps",
                type=int,
                default=None,
                help="largest number of steps (the run stops early at the goal; a demo "
                "without one, such as adaptive-cruise, stops at its duration)",
            )
            cmd.add_argument(
                "--full",
                action="store_true",
                help="run every step, also after the goal is reached",
            )
            cmd.add_argument("--json", action="store_true", help="print one JSON object")
            cmd.add_argument("--save", metavar="OUT.mp4", help="also save an mp4 animation")
            cmd.add_argument("--csv", metavar="OUT.csv", help="also write the time series")
    return parser


def run_demo(
    name: str,
    overrides: Sequence[str] = (),
    steps: int | None = None,
    full: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Run a demo as ``cbfdocs run`` does and return the JSON report.

    The run stops when the robot reaches the goal or after ``steps`` steps, whichever comes
    first; the report's ``stopped`` says which.

    Parameters
    ----------
    name : str
        Demo name.
    overrides : sequence of str
        ``KEY=VALUE`` pairs.
    steps : int, optional
        Largest number of steps (default: the demo's, enough for its slowest settings).
    full : bool, optional
        Run every step, also after the goal is reached (``--full``).
    progress : callable, optional
        Called after every step (see :func:`cbfdocs.sim.simulate`).

    Returns
    -------
    dict
        ``demo``, ``steps`` (the largest number of steps), ``steps_run`` (the steps taken),
        ``dt``, ``command`` (the command line that reproduces the run),
        ``params`` and the demo's metrics. Non-finite numbers are None.
    """
    spec = get_demo(name)
    config = apply_overrides(spec.config_cls(), overrides)
    return run_config(name, config, steps, full, progress)


def run_config(
    name: str,
    config: Any,
    steps: int | None = None,
    full: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Run a demo's configuration exactly as its ``cbfdocs run`` command line does.

    A gallery table built from these reports prints, in each report's ``command``, the
    command line that gives the same numbers.

    Parameters
    ----------
    name : str
        Demo name.
    config : dataclass instance
        The demo's configuration.
    steps : int, optional
        Largest number of steps (default: the demo's).
    full : bool, optional
        Run every step, also after the goal is reached (``--full``).
    progress : callable, optional
        Called after every step (see :func:`cbfdocs.sim.simulate`).

    Returns
    -------
    dict
        The report of :func:`run_demo`.

    Examples
    --------
    >>> from cbfdocs.scenarios.point_robot import PointRobotConfig
    >>> report = run_config("point-robot", PointRobotConfig(alpha=0.5), steps=200)
    >>> report["command"]
    'cbfdocs run point-robot --set alpha=0.5 --steps 200'
    >>> report["violations"]
    0
    """
    spec = get_demo(name)
    n_steps = spec.steps_for(config) if steps is None else steps
    if n_steps < 1:
        raise InvalidParameterError(f"--steps={n_steps} is out of range: must be >= 1")
    scenario = spec.make(config)
    traj = simulate(scenario, n_steps, until=None if full else scenario.at_goal, progress=progress)
    report: dict[str, Any] = {
        "demo": name,
        "steps": n_steps,
        "steps_run": len(traj) - 1,
        "dt": config.dt,
        "command": run_command(name, config, steps, full),
        "params": config_to_dict(config),
    }
    report.update(scenario.metrics(traj))
    report = strict_json_values(report)
    report["_trajectory"] = traj
    report["_scenario"] = scenario
    return report


def run_command(name: str, config: Any, steps: int | None = None, full: bool = False) -> str:
    """The ``cbfdocs run`` command line that reproduces a run of ``config``.

    Parameters
    ----------
    name : str
        Demo name.
    config : dataclass instance
        The run's configuration; only fields that differ from the defaults are written.
    steps : int, optional
        ``--steps``, if not the demo's default.
    full : bool, optional
        ``--full``: every step, also after the goal.

    Returns
    -------
    str
        For example ``"cbfdocs run point-robot --set alpha=0.5 --steps 200"``.
    """
    pairs = (shlex.quote(pair) for pair in changed_settings(config))  # "a;b" needs quotes
    parts = ["cbfdocs", "run", name, *(f"--set {pair}" for pair in pairs)]
    if steps is not None:
        parts.append(f"--steps {steps}")
    if full:
        parts.append("--full")
    return " ".join(parts)


def strict_json_values(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None, recursively.

    JSON (RFC 8259) has no Infinity or NaN; Python's ``json`` would write them anyway and
    strict parsers reject the result. Every such field documents what None means.

    Parameters
    ----------
    value : Any
        A report: dicts, lists, tuples, numbers, strings.

    Returns
    -------
    Any
        The same structure with plain Python numbers.
    """
    if isinstance(value, dict):
        return {k: strict_json_values(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict_json_values(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``cbfdocs`` command.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 2 on bad input, 1 on a defect.
    """
    try:
        args = _build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse has printed its one-line error (or --help)
        return int(exc.code or 0)
    try:
        if args.command == "list":
            _print_list(args.demo)
        elif args.command == "run":
            _run(args)
        else:
            from .interactive import play

            play(args.demo, args.overrides)
    except BrokenPipeError:  # the reader went away (`cbfdocs list | head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except DefectError as exc:
        print(f"cbfdocs: defect: {exc}", file=sys.stderr)
        return 1
    except CbfdocsError as exc:
        print(f"cbfdocs: error: {exc}", file=sys.stderr)
        return 2
    return 0


def _print_list(demo: str | None) -> None:
    names = [demo] if demo else list(DEMOS)
    for name in names:
        spec = get_demo(name)
        print(f"{name:20s} {spec.title}")
        if demo:
            print(f"  {'key':16s} {'default':24s} {'unit':8s} description")
            for row in describe(spec.config_cls):
                default = row.default if len(row.default) <= 24 else row.default[:21] + "..."
                print(f"  {row.key:16s} {default:24s} {row.unit:8s} {row.help}; {row.form}")
            units = spec.make.report_units  # type: ignore[attr-defined]
            if units:
                print("  report counts:")
                for key, unit in units.items():
                    print(f"    {key:20s} {unit}")


def _run(args: argparse.Namespace) -> None:
    save = check_output_path("--save", args.save, suffix=".mp4")
    csv = check_output_path("--csv", args.csv)
    spec = get_demo(args.demo)
    config = apply_overrides(spec.config_cls(), args.overrides)
    for line in preset_notes(spec.config_cls, args.overrides):
        print(f"cbfdocs: note: {line}", file=sys.stderr)
    for line in spec.make(config).warnings():
        print(f"cbfdocs: warning: {line}", file=sys.stderr)
    at_terminal = sys.stderr.isatty()  # notes for a person waiting, not for logs or tests
    if at_terminal and not compiled_cache_present():
        print(
            "cbfdocs: compiling the QP kernel once (about 20 s); later runs start at once",
            file=sys.stderr,
        )
    progress = ProgressLine() if at_terminal else None
    report = run_demo(args.demo, args.overrides, args.steps, args.full, progress)
    traj = report.pop("_trajectory")
    scenario = report.pop("_scenario")
    if save is not None:
        _write_atomically(save, lambda path: _save_animation(scenario, traj, spec.title, path))
    if csv is not None:
        _write_atomically(csv, lambda path: write_csv(traj, path))
    if args.json:
        print(json.dumps(report, allow_nan=False))
        return
    for key, value in report.items():
        if key != "params":
            shown = value if isinstance(value, str | int | float) else json.dumps(value)
            print(f"{key:24s} {json.dumps(value) if isinstance(value, bool) else shown}")


def check_output_path(option: str, path: str | None, suffix: str | None = None) -> Path | None:
    """Check, before a run, that an output file can be written where the user asked.

    Parameters
    ----------
    option : str
        The option's name, for the message (``"--save"``).
    path : str or None
        The path given (None: the option was not used).
    suffix : str, optional
        The file name's required ending (``".mp4"``: the writer picks the format from it).

    Returns
    -------
    pathlib.Path or None
        The path.

    Raises
    ------
    InvalidParameterError
        If its directory does not exist or cannot be written, the path is a directory, or
        its name does not end in ``suffix``.
    """
    if path is None:
        return None
    out = Path(path)
    folder = out.parent if str(out.parent) else Path(".")
    if out.is_dir():
        raise InvalidParameterError(f"{option} {path}: is a directory, not a file name")
    if suffix is not None and out.suffix.lower() != suffix:
        raise InvalidParameterError(
            f"{option} {path}: the file name must end in {suffix} (e.g. run{suffix})"
        )
    if not folder.is_dir():
        raise InvalidParameterError(f"{option} {path}: the directory {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise InvalidParameterError(f"{option} {path}: the directory {folder} is not writable")
    return out


def _write_atomically(path: Path, write: Callable[[Path], None]) -> None:
    """Write through a temporary file in the same directory, then rename: a failed write
    leaves nothing half-written at ``path``."""
    partial = path.with_name(f".{path.stem}.partial{path.suffix}")
    try:
        write(partial)
        os.replace(partial, path)
    finally:
        partial.unlink(missing_ok=True)


def _save_animation(scenario: Any, traj: Trajectory, title: str, path: Path) -> None:
    """The scenario's animation: the scene, with the demo's own layers where it has some."""
    from .viz import configure_ffmpeg

    configure_ffmpeg()
    scenario.animation(traj, title=title).save(str(path))


def write_csv(traj: Trajectory, path: Path) -> None:
    """Write a run's time series as CSV: one row per recorded state.

    Columns: ``t``, the state ``x0, x1, ...``, ``u_nom0, ...``, ``u0, ...`` (the inputs
    applied from that state; zero on the final row), ``min_h``, ``status``, ``n_active``,
    ``delta``, ``qp_feasible`` and one ``h<i>`` per barrier column. A group of agents (a
    state of shape ``(N, 2)`` per row) writes agent ``i``'s coordinate ``j`` as ``x<i>_<j>``
    (and ``u_nom<i>_<j>``, ``u<i>_<j>``) and its smallest barrier as ``h<i>``; a single robot
    also gets one ``surface_distance<i>`` per obstacle.

    Parameters
    ----------
    traj : Trajectory
        A recorded run.
    path : pathlib.Path
        Where to write.
    """
    from .sim import surface_distances
    from .status import SafetyStatus

    steps = len(traj)
    x, u_nom, u = (np.asarray(a).reshape(steps, -1) for a in (traj.x, traj.u_nom, traj.u))
    m = traj.h.shape[1]
    group = traj.x.ndim == 3
    surface = np.zeros((steps, 0)) if group else surface_distances(traj)
    header = (
        ["t"]
        + _column_names("x", traj.x.shape[1:])
        + _column_names("u_nom", traj.u_nom.shape[1:])
        + _column_names("u", traj.u.shape[1:])
        + ["min_h", "status", "n_active", "delta", "qp_feasible"]
        + [f"h{i}" for i in range(m)]
        + [f"surface_distance{i}" for i in range(surface.shape[1])]
    )
    with path.open("w", newline="", encoding="utf-8") as stream:
        writer = csv_module.writer(stream)
        writer.writerow(header)
        for k in range(steps):
            min_h = float(traj.min_h[k])
            writer.writerow(
                [f"{traj.t[k]:.6g}"]
                + [f"{v:.9g}" for v in (*x[k], *u_nom[k], *u[k])]
                + [
                    f"{min_h:.9g}" if math.isfinite(min_h) else "",
                    SafetyStatus(int(traj.status[k])).name.lower(),
                    int(traj.n_active[k]),
                    f"{traj.delta[k]:.9g}",
                    int(bool(traj.qp_feasible[k])),
                ]
                + [f"{v:.9g}" if math.isfinite(v) else "" for v in (*traj.h[k], *surface[k])]
            )


def _column_names(prefix: str, shape: tuple[int, ...]) -> list[str]:
    """``x0, x1, ...`` for a vector per row; ``x0_0, x0_1, x1_0, ...`` for one per agent."""
    if len(shape) == 1:
        return [f"{prefix}{i}" for i in range(shape[0])]
    return [f"{prefix}{i}_{j}" for i in range(shape[0]) for j in range(shape[1])]


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
