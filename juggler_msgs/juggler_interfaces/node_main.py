"""The one ``main()`` every node's console entry point uses, and the executor every node spins
on."""

from __future__ import annotations

import gc
import os
import signal
import threading
from typing import Any, Callable

import rclpy
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from juggler_interfaces.dds_profile import ensure_fastdds_profile

#: ``events`` (default) or ``single``: which rclpy executor the nodes spin on.
EXECUTOR_ENV = 'JUGGLER_EXECUTOR'
#: a directory: every node profiles its spin with cProfile and writes NODE-PID.prof there at exit
#: (``python -m pstats FILE``); where a node's CPU goes, measured in the running graph
PROFILE_ENV = 'JUGGLER_PROFILE'
#: Wall seconds per spin slice. EventsExecutor needs a finite timeout (see :func:`spin`); the
#: slice only bounds how late a shutdown is noticed, it costs nothing per callback.
SPIN_SLICE_S = 0.5


def make_executor(context: rclpy.Context | None = None) -> Executor:
    """rclpy's EventsExecutor unless ``JUGGLER_EXECUTOR=single``.

    Why EventsExecutor: it dispatches in C++ from the middleware's event callbacks instead of
    rebuilding a wait set in Python per callback, several times cheaper per message (measured
    in docs/results.md), and every lockstep node handles 500-1000 messages per sim second.
    SingleThreadedExecutor stays available as the reference (and for A/B measurements).
    """
    if os.environ.get(EXECUTOR_ENV, 'events') == 'single':
        return SingleThreadedExecutor(context=context)
    return EventsExecutor(context=context)


def install_stop_handlers() -> threading.Event:
    """SIGINT and SIGTERM set the returned event; the spin loop sees it within one slice.

    Instead of rclpy's own handlers, which shut the context down at once: a callback that was
    publishing at that moment then fails, and EventsExecutor logs it as FATAL with a traceback
    on every Ctrl-C. Use with ``rclpy.init(signal_handler_options=SignalHandlerOptions.NO)``
    (:func:`init`).
    """
    stop = threading.Event()

    def handler(signum: int, frame: Any) -> None:
        stop.set()

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    return stop


def init(args: list[str] | None = None) -> threading.Event:
    """``rclpy.init`` with our stop handlers; returns the stop event for :func:`spin`."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    return install_stop_handlers()


def spin(executor: Executor, stop: threading.Event | None = None) -> None:
    """Spin ``executor`` until ``stop`` is set (Ctrl-C, SIGTERM) or its context shuts down.

    In finite slices, not ``executor.spin()``: rclpy 7.1.6's EventsExecutor never runs a
    callback when ``spin()``, ``spin_once()`` or ``spin_until_future_complete()`` get no
    timeout (they block forever, deaf to SIGINT and SIGTERM), while with a timeout it works.
    That is why ``rclpy.spin(node, EventsExecutor())`` left the simulator waiting at start-up.
    """
    while executor.context.ok() and not (stop is not None and stop.is_set()):
        executor.spin_once(timeout_sec=SPIN_SLICE_S)


def _spin_profiled(executor: Executor, stop: threading.Event, path: str) -> None:
    """:func:`spin` under cProfile (the executor's callbacks run in this thread), dumped to path.

    Timed by this thread's CPU clock, not the wall clock: on a shared machine a wall-clock
    profile charges whatever function was running to the moments the process waited for a core.
    """
    import cProfile
    import time
    profiler = cProfile.Profile(time.thread_time)
    profiler.enable()
    try:
        spin(executor, stop)
    finally:
        profiler.disable()
        os.makedirs(os.path.dirname(path) or '.', exist_ok=True)
        profiler.dump_stats(path)


def run_node(factory: Callable[[], Node], args: list[str] | None = None) -> None:
    """Init rclpy, build the node, spin until Ctrl-C/SIGTERM/shutdown, clean up.

    Every node gets the large-data Fast DDS profile (unless the user set one), so a node started
    alone with ``ros2 run`` or ``juggler node`` can exchange stereo images without loss.
    """
    ensure_fastdds_profile()
    stop = init(args)
    node = None
    executor = None
    try:
        node = factory()
        executor = make_executor()
        executor.add_node(node)
        # Everything built so far (the imported modules, the node, its models) lives as long as
        # the process: out of the collector's reach, a full (generation-2) collection scans
        # only what the node keeps while it runs. Each node starts with ~38,000 tracked objects,
        # whose full collection took 10-15 ms of CPU (docs/results.md, issue 11): a stall of
        # several control ticks whenever one came, in any node of the frame chain.
        gc.freeze()
        profile_dir = os.environ.get(PROFILE_ENV)
        if profile_dir:
            _spin_profiled(executor, stop, os.path.join(
                profile_dir, f'{node.get_name()}-{os.getpid()}.prof'))
        else:
            spin(executor, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # A callback that was publishing when SIGTERM shut the context down fails with "context
        # is invalid": that is the shutdown, not an error. Anything else is re-raised.
        if rclpy.ok():
            raise
    finally:
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
