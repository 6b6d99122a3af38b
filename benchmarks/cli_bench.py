"""Start-up of the command line: ``cbfdocs list`` never pays for torch.

Each command runs in a fresh interpreter, alternating with the reference (a bare
``python -c pass``) and with ``import torch`` (what every command paid before demo 4's
modules were deferred), so machine drift lands in both sides of each ratio.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time

from .report import goal_line, say, section, table
from .timing import format_seconds

__all__ = ["run_cli_section"]

#: The commands timed, and the reference they are compared with.
COMMANDS = {
    "python -c pass (reference)": [sys.executable, "-c", "pass"],
    "cbfdocs list": [sys.executable, "-m", "cbfdocs.cli", "list"],
    "cbfdocs list herding": [sys.executable, "-m", "cbfdocs.cli", "list", "herding"],
    "python -c 'import torch'": [sys.executable, "-c", "import torch"],
}
ROUNDS = 5


def _wall_time(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - start


def run_cli_section() -> None:
    """Print the start-up times of ``cbfdocs list`` against a bare interpreter and torch."""
    say(section("command line start-up (fresh interpreter each)"))
    times: dict[str, list[float]] = {name: [] for name in COMMANDS}
    for _ in range(ROUNDS):  # alternate, so drift hits every command alike
        for name, command in COMMANDS.items():
            times[name].append(_wall_time(command))
    median = {name: statistics.median(values) for name, values in times.items()}
    reference = median["python -c pass (reference)"]
    torch_import = median["python -c 'import torch'"]
    rows = [
        [name, format_seconds(value), f"{value / reference:.1f}x"]
        for name, value in median.items()
    ]
    say(table(["command", f"median of {ROUNDS}", "vs bare python"], rows))
    listed = median["cbfdocs list"]
    say(
        goal_line(
            "cbfdocs list starts faster than importing torch alone",
            listed < torch_import,
            f"{format_seconds(listed)} against {format_seconds(torch_import)}",
        )
    )
