"""What a real-time run's bag says about its timing (no ROS; reads the bag with rosbags).

* **Exposure-to-torque latency**: every torque command carries ``source_exposure``, the exposure
  stamp of the camera frame behind its reference (the observer's ``last_measurement``, carried by
  the law's reference). The first command of a frame is the first one carrying its stamp; its
  latency is that command's stamp (the control tick whose torque is the first computed from the
  frame) minus the exposure stamp. Wall-clock stamps in real time: render, read-out, transport,
  stereo, observer, law and the wait for the next control tick are all in it.
* **Missed control cycles**: from the simulator's joint-state stamps (a gap of n periods is
  n - 1 missed ticks) and, when the bag has them, the simulator's ``missed_cycles`` and
  ``cycles`` counters on /diagnostics.
* **Observer error of the states in use**: in real time each frame's burst supersedes the
  states an earlier frame gave the same ticks, so for each tick the state published last is the
  one the controller tracked; it is compared with the truth of that very tick (the same stamp:
  one grid), over all ticks and over those more than ``FLIGHT_MARGIN_S`` from an impact.
* **CPU per node**: every node's /diagnostics carries ``cpu_s`` (its process's CPU seconds);
  the growth over the run divided by the simulated seconds in between is CPU-s per sim-s.
* **Where the latency accumulates**: each node of the chain counts how old a frame is where it
  first reaches it and where its output for it leaves (``age_ms/<point>`` gauges,
  juggler_interfaces.frame_age); the last value of each, in the chain's order.
* **Message rates**: every node's input and output counters (``in/<topic>``, the observer's
  ``states_published``, ...) per sim second, from their growth over the run.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.highlevel import AnyReader

from .reading import per_tick

COMMAND_TOPIC = '/joint_torque_cmd'
JOINT_STATES_TOPIC = '/joint_states'
DIAGNOSTICS_TOPIC = '/diagnostics'
SIM_NODE = 'juggler_sim'
STATES_TOPIC = '/ball/states'
TRUTH_TOPIC = '/sim/ball_truth'
IMPACTS_TOPIC = '/sim/impacts'
#: "in flight": states further than this from every impact (s)
FLIGHT_MARGIN_S = 0.02
#: the chain's nodes in the order a frame passes them (for the hop-by-hop ages)
CHAIN = ('stereo_camera', 'stereo_processor', 'ball_observer', 'mirror_law', 'wall_law',
         'torque_controller')
#: the counters reported as rates (per sim second): inputs (``in/...``) and these outputs
RATE_COUNTERS = ('cycles', 'missed_cycles', 'frames', 'states_published', 'trajectories_published',
                 'commands',
                 # the controller's ticks without a reference of their own (a late frame)
                 'extrapolated_reference', 'older_reference', 'stale_reference_hold',
                 'no_reference_hold')


def _ns(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


@dataclass
class LatencyStats:
    frames: int                 # frames that reached a torque command
    p50_ms: float
    p99_ms: float
    max_ms: float


@dataclass
class ObserverInUse:
    states: int
    position_rms_mm: float
    velocity_rms_cm_s: float
    in_flight_states: int
    in_flight_position_rms_mm: float
    in_flight_velocity_rms_cm_s: float


def observer_in_use(states: dict[tuple[int, int], tuple], truth: dict[tuple[int, int], tuple],
                    impacts_ns: list[int]) -> ObserverInUse | None:
    """``states``/``truth``: (stamp, ball id) -> (position, velocity); the last state per key."""
    keys = sorted(k for k in states if k in truth)
    if not keys:
        return None
    dp = np.array([np.subtract(states[k][0], truth[k][0]) for k in keys])
    dv = np.array([np.subtract(states[k][1], truth[k][1]) for k in keys])
    stamps = np.array([k[0] for k in keys])
    hits = np.sort(np.asarray(impacts_ns, dtype=np.int64))
    flight = np.ones(len(stamps), dtype=bool)
    if len(hits):
        i = np.searchsorted(hits, stamps)
        left, right = hits[np.clip(i - 1, 0, len(hits) - 1)], hits[np.clip(i, 0, len(hits) - 1)]
        flight = np.minimum(np.abs(stamps - left), np.abs(stamps - right)) > FLIGHT_MARGIN_S * 1e9

    def rms(d: np.ndarray) -> float:
        return float(np.sqrt(np.mean(np.sum(d * d, axis=1)))) if len(d) else float('nan')
    return ObserverInUse(len(keys), rms(dp) * 1e3, rms(dv) * 1e2, int(flight.sum()),
                         rms(dp[flight]) * 1e3, rms(dv[flight]) * 1e2)


@dataclass
class RealtimeAnalysis:
    latency: LatencyStats | None
    ticks_published: int = 0
    missed_from_stamps: int = 0
    missed_per_1000: float = float('nan')
    sim_missed_cycles: int | None = None     # the simulator's own counter (diagnostics)
    sim_cycles: int | None = None
    cpu_per_sim_s: dict[str, float] = field(default_factory=dict)
    observer: ObserverInUse | None = None
    #: the torque controller's own count (its /diagnostics), lossless whatever the recorder kept
    controller_latency: str = ''
    #: (node, point, 'p50 .. p99 .. max .. n ..') in the chain's order: a frame's age (ms)
    hop_ages: list[tuple[str, str, str]] = field(default_factory=list)
    #: node -> counter -> per sim second
    rates: dict[str, dict[str, float]] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)


def latency_stats(commands: list[tuple[int, int]]) -> LatencyStats | None:
    """``commands``: (stamp, source_exposure) ns of each torque command, any order."""
    first: dict[int, int] = {}
    for stamp, exposure in commands:
        if exposure > 0 and (exposure not in first or stamp < first[exposure]):
            first[exposure] = stamp
    if not first:
        return None
    ms = np.array([(s - e) * 1e-6 for e, s in first.items()])
    return LatencyStats(len(ms), float(np.percentile(ms, 50)), float(np.percentile(ms, 99)),
                        float(ms.max()))


def missed_ticks(stamps_ns: list[int]) -> tuple[int, int]:
    """(ticks seen, ticks missing) from the simulator's joint-state stamps (one per tick)."""
    s = np.unique(np.asarray(stamps_ns, dtype=np.int64))
    if len(s) < 3:
        return len(s), 0
    gaps = np.diff(s)
    period = int(np.median(gaps))
    return len(s), int(np.sum(np.round(gaps / period).astype(np.int64) - 1))


def cpu_per_sim_second(samples: dict[str, list[tuple[float, float]]]) -> dict[str, float]:
    """``samples[node]``: (sim seconds, cpu seconds) pairs; growth of CPU per simulated second."""
    out = {}
    for node, pairs in samples.items():
        pairs = sorted(pairs)
        if len(pairs) >= 2 and pairs[-1][0] > pairs[0][0]:
            out[node] = (pairs[-1][1] - pairs[0][1]) / (pairs[-1][0] - pairs[0][0])
    return out


def analyze_realtime(bag: str | Path) -> RealtimeAnalysis:
    commands: list[tuple[int, int]] = []
    joint_stamps: list[int] = []
    cpu: dict[str, list[tuple[int, float]]] = defaultdict(list)
    sim_counters: dict[str, int] = {}
    states: dict[tuple[int, int], tuple] = {}
    truth: dict[tuple[int, int], tuple] = {}
    impacts: list[int] = []
    controller_latency = ''
    ages: dict[tuple[str, str], str] = {}
    counters: dict[tuple[str, str], list[tuple[float, float]]] = defaultdict(list)
    with AnyReader([Path(bag)]) as reader:
        wanted = [c for c in reader.connections
                  if c.topic in (COMMAND_TOPIC, JOINT_STATES_TOPIC, DIAGNOSTICS_TOPIC,
                                 STATES_TOPIC, TRUTH_TOPIC, IMPACTS_TOPIC)]
        # in log-time order (rosbags reads every connection when given none: a bag without
        # these topics has none)
        for conn, _, raw in reader.messages(connections=wanted) if wanted else ():
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic in (STATES_TOPIC, TRUTH_TOPIC):
                target = states if conn.topic == STATES_TOPIC else truth
                for tick in per_tick(msg):
                    t = _ns(tick.header.stamp)
                    for b in tick.balls:
                        if conn.topic == STATES_TOPIC and b.status == 2:   # LOST: no estimate
                            continue
                        target[(t, int(b.id))] = ((b.position.x, b.position.y, b.position.z),
                                                  (b.velocity.x, b.velocity.y, b.velocity.z))
            elif conn.topic == IMPACTS_TOPIC:
                impacts.append(_ns(msg.header.stamp))
            elif conn.topic == COMMAND_TOPIC:
                exposure = getattr(msg, 'source_exposure', None)   # older bags lack it
                commands.append((_ns(msg.header.stamp), _ns(exposure) if exposure else 0))
            elif conn.topic == JOINT_STATES_TOPIC:
                joint_stamps.append(_ns(msg.header.stamp))
            else:
                t = _ns(msg.header.stamp)
                for status in msg.status:
                    node = status.name.rsplit('/', 1)[-1]
                    values = {kv.key: kv.value for kv in status.values}
                    if 'cpu_s' in values:
                        cpu[node].append((t, float(values['cpu_s'])))
                    if values.get('exposure_to_torque_ms'):
                        controller_latency = values['exposure_to_torque_ms']
                    for key, value in values.items():
                        if key.startswith('age_ms/') and value:
                            ages[(node, key[len('age_ms/'):])] = value
                        elif key.startswith('in/') or key in RATE_COUNTERS:
                            counters[(node, key)].append((t * 1e-9, float(value)))
                    if node == SIM_NODE:
                        for key in ('missed_cycles', 'cycles'):
                            if key in values:
                                sim_counters[key] = max(sim_counters.get(key, 0),
                                                        int(values[key]))
    seen, missing = missed_ticks(joint_stamps)
    # diagnostics are stamped with the node's clock: the wall clock in real time (the
    # simulator's time base there), sim time in lockstep: either way stamp seconds are sim seconds
    samples = {node: [(t * 1e-9, c) for t, c in pairs] for node, pairs in cpu.items()}
    total = seen + missing
    missed_cycles = sim_counters.get('missed_cycles')
    cycles = sim_counters.get('cycles')
    if cycles:
        per_1000 = 1000.0 * (missed_cycles or 0) / (cycles + (missed_cycles or 0))
    else:
        per_1000 = 1000.0 * missing / total if total else float('nan')
    order = {n: i for i, n in enumerate(CHAIN)}
    hop_ages = [(node, point, v) for (node, point), v in
                sorted(ages.items(), key=lambda kv: order.get(kv[0][0], len(CHAIN)))]
    rates: dict[str, dict[str, float]] = defaultdict(dict)
    for (node, key), pairs in counters.items():
        rate = cpu_per_sim_second({key: pairs})   # the same growth per sim second
        if key in rate:
            rates[node][key] = rate[key]
    return RealtimeAnalysis(latency_stats(commands), seen, missing, per_1000, missed_cycles,
                            cycles, cpu_per_sim_second(samples),
                            observer_in_use(states, truth, impacts), controller_latency,
                            hop_ages, dict(rates))


def format_realtime(rt: RealtimeAnalysis) -> list[str]:
    lines = []
    if rt.latency is not None:
        lat = rt.latency
        lines.append(f'exposure-to-torque latency: p50 {lat.p50_ms:.1f} ms, p99 {lat.p99_ms:.1f} '
                     f'ms, max {lat.max_ms:.1f} ms over {lat.frames} frames')
    if rt.controller_latency:
        lines.append(f'exposure-to-torque latency, the controller\'s own count: '
                     f'{rt.controller_latency} (ms, newest frames)')
    if rt.sim_cycles is not None:
        lines.append(f'missed control cycles: {rt.sim_missed_cycles or 0} of '
                     f'{rt.sim_cycles + (rt.sim_missed_cycles or 0)} '
                     f'({rt.missed_per_1000:.2f} per 1000; simulator diagnostics)')
    if rt.ticks_published:
        lines.append(f'joint states: {rt.ticks_published} ticks, {rt.missed_from_stamps} '
                     f'missing between their stamps')
    if rt.observer is not None:
        o = rt.observer
        lines.append(
            f"observer, the state in use per tick (the newest burst's) vs truth: "
            f"position RMS {o.position_rms_mm:.2f} mm, velocity RMS "
            f"{o.velocity_rms_cm_s:.2f} cm/s over {o.states} ticks; in flight "
            f"(> {FLIGHT_MARGIN_S * 1e3:.0f} ms from an impact) {o.in_flight_position_rms_mm:.2f} "
            f"mm, "
            f"{o.in_flight_velocity_rms_cm_s:.2f} cm/s ({o.in_flight_states} ticks)"
        )
    if rt.hop_ages:
        lines.append('a frame\'s age where it is (ms after exposure; p50 p99 max n):')
        lines += [f'  {node} {point}: {value}' for node, point, value in rt.hop_ages]
    if rt.rates:
        lines.append('messages per sim-s: ' + '; '.join(
            f'{node} ' + ', '.join(f'{k} {v:.0f}' for k, v in sorted(r.items()))
            for node, r in sorted(rt.rates.items(), key=lambda kv: kv[0])))
    if rt.cpu_per_sim_s:
        cpu = ', '.join(f'{n} {v:.2f}' for n, v in sorted(rt.cpu_per_sim_s.items()))
        lines.append(f'CPU-s per sim-s: {cpu} (total {sum(rt.cpu_per_sim_s.values()):.2f})')
    return lines
