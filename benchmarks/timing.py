"""timeit-style measurement: calibrated loops, several rounds, median and minimum."""

from __future__ import annotations

import statistics
import time
import timeit
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["Timing", "format_seconds", "measure", "measure_pair", "time_each"]


@dataclass(frozen=True)
class Timing:
    """Times per call of one measured function.

    Attributes
    ----------
    per_call : tuple of float
        Seconds per call, one value per round (or per single call for :func:`time_each`).
    number : int
        Calls per round.
    """

    per_call: tuple[float, ...]
    number: int

    @property
    def median(self) -> float:
        """Median time per call (s): the figure the tables report."""
        return statistics.median(self.per_call)

    @property
    def best(self) -> float:
        """Fastest round (s per call)."""
        return min(self.per_call)

    @property
    def spread(self) -> float:
        """``(max - min) / median`` over the rounds: how noisy the measurement was."""
        return (max(self.per_call) - min(self.per_call)) / self.median

    def scaled(self, factor: float) -> Timing:
        """The same timing with every value multiplied by ``factor`` (e.g. per instance)."""
        return Timing(tuple(t * factor for t in self.per_call), self.number)


def _calibrate(timer: timeit.Timer, min_round_time: float) -> tuple[int, float]:
    """Smallest number of calls in 1, 2, 5, 10, 20, ... whose loop takes ``min_round_time``."""
    number = 1
    while True:
        for factor in (1, 2, 5):
            count = number * factor
            elapsed = timer.timeit(count)
            if elapsed >= min_round_time:
                return count, elapsed / count
        number *= 10


def measure(
    func: Callable[[], object],
    *,
    rounds: int = 7,
    min_round_time: float = 0.05,
    max_total_time: float = 6.0,
) -> Timing:
    """Time ``func()`` like :mod:`timeit`: calibrate the loop length, then repeat rounds.

    Parameters
    ----------
    func : callable
        Function without arguments.
    rounds : int, optional
        Rounds to measure (the median over them is the reported figure).
    min_round_time : float, optional
        Each round's loop runs at least this long (s).
    max_total_time : float, optional
        Fewer rounds (never fewer than 3) when ``rounds`` would take longer than this (s).

    Returns
    -------
    Timing
        Seconds per call of every round.
    """
    timer = timeit.Timer(func, timer=time.perf_counter)
    func()  # warm-up: caches, lazy imports
    number, per_call = _calibrate(timer, min_round_time)
    affordable = int(max_total_time / max(per_call * number, 1e-12))
    n_rounds = max(3, min(rounds, affordable))
    totals = timer.repeat(repeat=n_rounds, number=number)
    return Timing(tuple(t / number for t in totals), number)


def measure_pair(
    first: Callable[[], object],
    second: Callable[[], object],
    *,
    rounds: int = 9,
    min_round_time: float = 0.1,
) -> tuple[Timing, Timing, float]:
    """Time two functions in alternating rounds, for a ratio that machine drift does not bias.

    On a shared machine the speed changes over seconds; timing one function and then the
    other lets that change into their ratio. Here round ``k`` of ``first`` runs right before
    round ``k`` of ``second``, and the ratio is the median of the per-round ratios.

    Parameters
    ----------
    first, second : callable
        Functions without arguments (each loop is calibrated on its own).
    rounds : int, optional
        Rounds of each (at least 3).
    min_round_time : float, optional
        Each round's loop runs at least this long (s).

    Returns
    -------
    first_timing, second_timing : Timing
        Seconds per call of every round.
    ratio : float
        Median over rounds of ``second``'s time per call over ``first``'s.
    """
    timers = [timeit.Timer(f, timer=time.perf_counter) for f in (first, second)]
    first()
    second()
    numbers = [_calibrate(timer, min_round_time)[0] for timer in timers]
    per_call: tuple[list[float], list[float]] = ([], [])
    for _ in range(max(3, rounds)):
        for timer, number, out in zip(timers, numbers, per_call, strict=True):
            out.append(timer.timeit(number) / number)
    ratios = [b / a for a, b in zip(*per_call, strict=True)]
    timings = [Timing(tuple(t), n) for t, n in zip(per_call, numbers, strict=True)]
    return timings[0], timings[1], statistics.median(ratios)


def time_each(func: Callable[[], object], calls: int, *, warmup: int = 10) -> Timing:
    """Time ``calls`` successive calls of ``func`` one by one (for frames, which change state).

    Parameters
    ----------
    func : callable
        Function without arguments.
    calls : int
        Timed calls.
    warmup : int, optional
        Untimed calls first.

    Returns
    -------
    Timing
        One value per call.
    """
    for _ in range(warmup):
        func()
    times = []
    for _ in range(calls):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return Timing(tuple(times), 1)


def format_seconds(seconds: float) -> str:
    """A duration with a readable unit and three significant digits, e.g. ``12.3 µs``."""
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6)):
        if seconds >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds / 1e-9:.3g} ns"
