"""The arm's stops as its driver saw them: the simulator's command watchdog, from its log.

juggler_sim.command_watchdog logs each stop (zero torque this long after it took the last
command; the command's age at that tick) and each resumption (a fresh command applied again), in
sim seconds from tick 0, whose wall-clock instant the simulator logs at the start. These are the
fault experiment's driver-side timings (docs/results.md, issue 14).
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass
from pathlib import Path

_STOP = re.compile(r'zero torque from t = ([\d.]+) s: ([\d.]+) ms after taking the last command, '
                   r'which was ([\d.]+) ms old')
_RESUME = re.compile(r'resumed at t = ([\d.]+) s: zero torque for ([\d.]+) s')
_T0 = re.compile(r'tick 0 at ([\d.]+) s \(wall clock\)')


@dataclass
class SimStop:
    at: float               # wall clock of the first zero-torque tick
    since_taken_ms: float
    command_age_ms: float
    resumed: float | None = None   # wall clock of the first fresh command again


def sim_stops(log: Path) -> list[SimStop]:
    """The simulator's stops from its log, in wall-clock instants."""
    t0, stops = 0.0, []
    for line in log.read_text(errors='replace').splitlines():
        if m := _T0.search(line):
            t0 = float(m.group(1))
        elif m := _STOP.search(line):
            stops.append(SimStop(t0 + float(m.group(1)), float(m.group(2)), float(m.group(3))))
        elif (m := _RESUME.search(line)) and stops:
            stops[-1].resumed = t0 + float(m.group(1))
    return stops


def wait_commanded(log: Path, fresh_for: float = 0.3, timeout: float = 60.0) -> bool:
    """Wait until the simulator applies fresh commands and has for ``fresh_for`` s (its log:
    the newest stop resumed that long ago); False if not within ``timeout``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        stops = sim_stops(log) if log.is_file() else []
        if stops and stops[-1].resumed is not None and \
                time.time() - stops[-1].resumed >= fresh_for:
            return True
        time.sleep(0.05)
    return False


def resumed_after(stops: list[SimStop], t: float) -> float | None:
    """The first instant after ``t`` the simulator applied a fresh command again."""
    return next((s.resumed for s in stops if s.resumed and s.resumed > t), None)


def stop_report(stops: list[SimStop], start: float, end: float) -> tuple[SimStop | None, str]:
    """The simulator's stop in progress at ``start`` or the first begun in [start, end]."""
    going = next((s for s in stops if s.at < start and (s.resumed is None or s.resumed > start)),
                 None)
    if going is not None:
        return None, (f'the arm was already at zero torque (late commands) since '
                      f'{(start - going.at) * 1e3:.0f} ms before')
    stop = next((s for s in stops if start <= s.at <= end), None)
    if stop is None:
        return None, 'no zero-torque stop in the window'
    return stop, (f'zero torque {stop.since_taken_ms:.1f} ms after the simulator took the last '
                  f'command (command {stop.command_age_ms:.1f} ms old at that tick)')
