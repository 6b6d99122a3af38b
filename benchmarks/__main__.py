"""``python -m benchmarks [--site-build]``: print every section of the benchmark report."""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence

from .cli_bench import run_cli_section
from .connectivity_bench import run_connectivity_section
from .dnn_bench import run_dnn_section
from .herding_bench import run_herding_section
from .machine import machine_rows
from .matrix_bench import run_matrix_section
from .multiagent_bench import run_multiagent_section
from .qp_bench import run_qp_section, run_slack_section
from .report import say, section, table
from .site_bench import ENV_FLAG, run_site_section, site_build_requested
from .window_bench import run_sim_section, run_window_section

SECTIONS = (
    "cli",
    "qp",
    "window",
    "site",
    "sim",
    "dnn",
    "multiagent",
    "matrix",
    "connectivity",
    "herding",
)


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """Command-line options."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks",
        description="Speed and size figures of cbfdocs, printed as a table (no assertions).",
    )
    parser.add_argument(
        "--site-build",
        action="store_true",
        help=f"also time a clean build of the site (a few minutes; same as {ENV_FLAG}=1)",
    )
    parser.add_argument(
        "--only",
        choices=SECTIONS,
        action="append",
        help="run only this section (repeatable); default: all",
    )
    return parser.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark and print the report.

    Parameters
    ----------
    argv : sequence of str, optional
        Command-line arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status (always 0: goals are information, not assertions).
    """
    args = parse_args(argv)
    wanted = set(args.only or SECTIONS)
    start = time.perf_counter()
    say(section("cbfdocs benchmarks: machine"))
    say(table(["what", "value"], machine_rows()))
    if "cli" in wanted:
        run_cli_section()
    if "qp" in wanted:
        run_qp_section()
        run_slack_section()
    if "window" in wanted:
        run_window_section()
    if "site" in wanted:
        run_site_section(site_build_requested(args.site_build))
    if "sim" in wanted:
        run_sim_section()
    if "dnn" in wanted:
        run_dnn_section()
    if "multiagent" in wanted:
        run_multiagent_section()
    if "matrix" in wanted:
        run_matrix_section()
    if "connectivity" in wanted:
        run_connectivity_section()
    if "herding" in wanted:
        run_herding_section()
    say(f"\nbenchmark finished in {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
