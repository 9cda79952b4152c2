"""``juggler run`` as a subprocess of an experiment: its output read on a thread (sim time,
deaths and respawns), its node processes, its domain, a clean stop."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from juggler_bringup.launcher import started_processes


class JugglerRun:
    """``juggler run ARGV --log-dir LOG_DIR``, started at once."""

    def __init__(self, argv: list[str], log_dir: Path) -> None:
        self.log_dir = log_dir
        self.lines: list[str] = []
        self.sim_time = 0.0
        self.proc = subprocess.Popen([sys.executable, '-m', 'juggler_bringup.cli', 'run', *argv,
                                      '--log-dir', str(log_dir)],
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line)
            if m := re.search(r'sim time\s+([\d.]+) s', line):
                self.sim_time = float(m.group(1))

    def wait_sim(self, seconds: float, timeout: float = 300.0) -> None:
        deadline = time.monotonic() + timeout
        while self.sim_time < seconds:
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f'the run ended or hung before sim time {seconds}: '
                                   + ''.join(self.lines[-20:]))
            time.sleep(0.05)

    def pid_of(self, node: str) -> int:
        return started_processes(self.log_dir)[node]

    def domain_id(self, timeout: float = 120.0) -> int:
        """The ROS_DOMAIN_ID the run printed."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if m := re.search(r'ROS_DOMAIN_ID=(\d+)', self.text()):
                return int(m.group(1))
            time.sleep(0.1)
        raise RuntimeError('juggler run printed no ROS_DOMAIN_ID: ' + self.text()[-2000:])

    def respawned_at(self, node: str, timeout: float = 60.0) -> float | None:
        """Wait for the launcher's line that ``node`` died and was started again; the wall
        instant it gives (None: not within ``timeout``)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if m := re.search(rf'node {node} died .* at ([\d.]+) \(wall clock\)', self.text()):
                return float(m.group(1))
            time.sleep(0.05)
        return None

    def stop(self, timeout: float = 120.0) -> int:
        """Ctrl-C: the run stops the recorder (closing the bag), then the graph."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        return self.finish(timeout)

    def finish(self, timeout: float = 300.0) -> int:
        try:
            rc = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.send_signal(signal.SIGINT)
            rc = self.proc.wait(timeout=60)
        self._reader.join(timeout=5)
        return rc

    def text(self) -> str:
        return ''.join(self.lines)
