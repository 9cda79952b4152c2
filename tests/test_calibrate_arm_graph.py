"""Arm identification through the real processes: the simulator (with a perturbed arm the
controller is not told about) and the torque controller run as nodes in lockstep, the calibration
publishes an excitation reference and records; the fit recovers the simulator's arm. And the
wait for the run: a slow driver is waited for, a silent or dead one named."""

import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from juggler_bringup.calibrate import live_excitation
from juggler_bringup.launcher import started_processes
from juggler_bringup.lockstep_progress import DriverDied, DriverStalled
from juggler_control.arm_identification import MotionData, identify, torque_rms
from juggler_control.arm_parameter_file import load_arm_model, write_parameter_file
from juggler_control.arm_perturbation import perturbed_arm
from juggler_control.excitation_trajectory import design_excitation


def test_calibrate_the_perturbed_simulator_through_the_graph(tmp_path):
    nominal = load_arm_model('buehgler')
    truth = perturbed_arm(nominal)
    rig = write_parameter_file(truth, tmp_path / 'arm_truth.yaml')
    exc, _ = design_excitation(nominal, duration=8.0, period=4.0, candidates=3, seed=1)
    t, q, qd, tau = live_excitation('buehgler', nominal, exc, {'arm_parameters': str(rig)},
                                    log_dir=tmp_path / 'logs')
    assert len(t) > 0.9 * 8.0 * 500.0
    split = int(0.75 * len(t))
    base, _, phys = identify(
        nominal, MotionData.from_states(t[:split], q[:split], qd[:split], tau[:split])
    )
    held = MotionData.from_states(t[split:], q[split:], qd[split:], tau[split:])
    assert np.all(torque_rms(base, phys.model, held) < 0.05 * torque_rms(base, nominal, held))
    true_beta = base.of(truth.theta())
    assert np.linalg.norm(phys.beta - true_beta) < 0.02 * np.linalg.norm(
        base.of(nominal.theta()) - true_beta
    )


def _pause_the_simulator(log_dir: Path, watchdog, pattern,
                         stop: threading.Event) -> threading.Thread:
    """A thread that waits for the run to reach 0.2 sim s, then plays ``pattern(pid, stop)`` on
    the simulator's process."""
    def run() -> None:
        while not stop.is_set():
            pid = started_processes(log_dir).get('juggler_sim')
            if pid is not None and (watchdog.sim_time or 0.0) > 0.2:
                pattern(pid, stop)
                return
            time.sleep(0.05)
    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


def _short_excitation():
    nominal = load_arm_model('buehgler')
    exc, _ = design_excitation(nominal, duration=2.0, period=2.0, candidates=1, seed=1)
    return nominal, exc


def test_a_slow_but_progressing_driver_is_waited_for(tmp_path):
    """The simulator stopped (SIGSTOP) for 1.5 s of every 1.7 s: the lockstep run crawls and
    takes many times the stall window, yet finishes, because its sim time keeps advancing."""
    nominal, exc = _short_excitation()
    stop = threading.Event()

    def crawl(pid: int, stop: threading.Event) -> None:
        while not stop.is_set():
            os.kill(pid, signal.SIGSTOP)
            time.sleep(1.5)
            os.kill(pid, signal.SIGCONT)
            time.sleep(0.2)

    threads = []
    started = time.monotonic()
    try:
        t, _, _, _ = live_excitation(
            'buehgler', nominal, exc, log_dir=tmp_path / 'logs', stall_timeout=3.0,
            on_started=lambda d, w: threads.append(_pause_the_simulator(d, w, crawl, stop)))
    finally:
        stop.set()
    wall = time.monotonic() - started
    assert len(t) > 0.9 * 2.0 * 500.0
    assert wall > 4 * 3.0, f'the pauses did not slow the run ({wall:.1f} s wall)'


def test_a_silent_driver_is_named_stalled(tmp_path):
    nominal, exc = _short_excitation()
    stop = threading.Event()

    def freeze(pid: int, stop: threading.Event) -> None:
        os.kill(pid, signal.SIGSTOP)
        stop.wait()
        os.kill(pid, signal.SIGCONT)

    try:
        with pytest.raises(DriverStalled, match='sim time stuck at') as err:
            live_excitation('buehgler', nominal, exc, log_dir=tmp_path / 'logs',
                            stall_timeout=3.0,
                            on_started=lambda d, w: _pause_the_simulator(d, w, freeze, stop))
    finally:
        stop.set()
    assert err.value.sim_time is not None and 0.2 < err.value.sim_time < 2.0


def test_a_dead_driver_is_named(tmp_path):
    nominal, exc = _short_excitation()
    stop = threading.Event()

    def kill(pid: int, stop: threading.Event) -> None:
        os.kill(pid, signal.SIGKILL)

    with pytest.raises(DriverDied, match=r'juggler_sim exited \(code -9\) at sim'):
        live_excitation('buehgler', nominal, exc, log_dir=tmp_path / 'logs',
                        on_started=lambda d, w: _pause_the_simulator(d, w, kill, stop))


def test_a_lost_first_reference_is_sent_again_when_the_simulator_waits(monkeypatch):
    """The reference for the first tick the controller waits for may be lost (sent before the
    controller's reader had matched ours: seen in CI, the run stalled at 0.002 s): the
    simulator's resend of its newest joint state brings it again, and the run goes on."""
    from rclpy.publisher import Publisher

    from juggler_msgs.msg import JointReferenceTrajectory
    publish, lost = Publisher.publish, []

    def lose_the_first_reference(self, msg):
        if isinstance(msg, JointReferenceTrajectory) and not lost:
            lost.append(msg.header.stamp.nanosec)
            return None
        return publish(self, msg)

    monkeypatch.setattr(Publisher, 'publish', lose_the_first_reference)
    nominal = load_arm_model('buehgler')
    exc, _ = design_excitation(nominal, duration=1.0, period=1.0, candidates=2, seed=1)
    t, q, qd, tau = live_excitation('buehgler', nominal, exc, stall_timeout=60.0)
    assert lost == [2_000_000]
    assert t[-1] >= 0.99 and len(t) >= 490, f'{len(t)} samples up to {t[-1]:.3f} s'
