"""``juggler calibrate proof``: nominal files vs calibrated files on a perturbed rig, one table.

Per robot (the Buehgler with ``one_ball``, the wall arm with ``wall``), every step through the
project's own commands:

1. ``juggler calibrate perturb``: the simulator's wrong rig (link masses and inertias +-25 %,
   viscous and Coulomb friction added, the camera pair moved 5 cm and turned 2 degrees,
   restitution 0.75); only the simulator and the camera node are told.
2. ``juggler calibrate arm --live``: the excitation through the simulator and torque-controller
   processes, least squares -> the controller's (and the law's) datasheet.
3. ``juggler calibrate cameras --simulate``: the striker's marker through a pose tour, rendered
   by the rig's cameras -> the processor's ``camera_pose``.
4. The scenario with the nominal files (the row "nominal").
5. The scenario with the calibrated arm and cameras and the nominal restitution: the juggle is the
   restitution's calibration run; ``juggler calibrate restitution`` on its bag -> the observer's
   priors and the laws' restitution (the mirror law's kappa0 = (1 - alpha) / (1 + alpha)).
6. The scenario with every calibrated file (the row "calibrated").

The table: tracking error (RMS of q - q_ref over every commanded tick, per joint, mrad), the
observer's in-flight position error against the truth, drops, the one-ball apex height RMS error
(after the first 10 impacts) and the wall hit-point RMS error (x, y; after the first 5 wall hits),
all from each run's bag.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

#: the scenario each robot juggles, and the apex set point the one-ball analysis scores
SCENARIOS = {'buehgler': 'one_ball', 'wall_arm': 'wall'}
ONE_BALL_SET_POINT = (0.0, 0.45, 0.62)
#: apex statistics leave out the first impacts (the drop converging), as the experiments do
SKIP_IMPACTS = 10
#: racket hits before the first wall hit in the wall scenario
WALL_PADDLE_HITS = 2


@dataclass
class RowScores:
    """One run's figures (None where the run has no such figure)."""

    label: str
    tracking_mrad: list[float]
    observer_mm: float | None
    strikes: int
    drops: int
    apex_rms_cm: float | None
    wall_hit_rms_cm: tuple[float, float] | None
    sim_s: float
    wall_s: float
    #: the simulator the row ran on: 'perturbed' (the rig calibrated), or 'nominal' (the
    #: simulator as the nominal files say: the reference the goals compare with)
    rig: str = 'perturbed'


def tracking_rms(bag: Path, robot: str) -> np.ndarray:
    """Per joint RMS (rad) of q - q_ref at every stamp with both a joint state and a reference,
    q_ref as the controller tracks it: clamped into the datasheet's range less the controller's
    margin (a law with a lost ball may publish anything; the controller refuses it), the
    difference wrapped into (-pi, pi] (joint 1 turns through +-pi)."""
    from rosbags.highlevel import AnyReader

    from juggler_bringup.bag_analysis.reading import per_tick
    from juggler_control.arm_parameter_file import load_arm_model
    from juggler_control.computed_torque import DEFAULT_JOINT_MARGIN

    arm = load_arm_model(robot)
    names = arm.names

    states: dict[int, list[float]] = {}
    refs: dict[int, list[float]] = {}
    with AnyReader([Path(bag)]) as reader:
        wanted = [c for c in reader.connections
                  if c.topic in ('/joint_states', '/joint_reference')]
        for conn, _, raw in reader.messages(connections=wanted):
            target = states if conn.topic == '/joint_states' else refs
            for msg in per_tick(reader.deserialize(raw, conn.msgtype)):
                key = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                order = [list(msg.name).index(n) for n in names]
                target[key] = [float(msg.position[i]) for i in order]
    stamps = sorted(set(states) & set(refs))
    if not stamps:
        raise ValueError(f'{bag}: no joint state with a reference of the same stamp')
    ref = np.clip(np.array([refs[s] for s in stamps]), arm.position_min + DEFAULT_JOINT_MARGIN,
                  arm.position_max - DEFAULT_JOINT_MARGIN)
    e = np.array([states[s] for s in stamps]) - ref
    e = (e + np.pi) % (2.0 * np.pi) - np.pi
    return np.sqrt(np.mean(e**2, axis=0))


def juggle(robot: str, label: str, overrides: list[str], out: Path, strikes: int,
           seed: int, reuse: bool = False, rig: str = 'perturbed') -> tuple[RowScores, Path]:
    """Run the robot's scenario (lockstep, dropped balls put back) until ``strikes`` striker
    impacts; score it from the bag (``reuse``: the bag an earlier run left, if complete)."""
    from juggler_bringup.bag_analysis import analyze_bag, apex_stats
    from juggler_bringup.bag_metadata import METADATA_FILE
    from juggler_bringup.experiments.harness import (
        WALL_RECORD_TOPICS,
        GraphRun,
        RunResult,
        run_retrying,
        seed_overrides,
    )

    scenario = SCENARIOS[robot]
    wanted = strikes + (WALL_PADDLE_HITS + 1 if robot == 'wall_arm' else 0)
    flight = 0.62 if robot == 'wall_arm' else 0.7

    def attempt():
        with GraphRun(label, [*seed_overrides(seed), *overrides], out, respawn_on_drop=True,
                      scenario=scenario, record_topics=WALL_RECORD_TOPICS) as run:
            run.until(lambda: run.probe.strikes >= wanted, max_sim=5.0 + 2.0 * flight * wanted)
            return run.finish(None)

    bag = out / 'bags' / label
    if reuse and (bag / METADATA_FILE).is_file():
        print(f'[{label}] reusing {bag}', flush=True)
        result = RunResult(label, bag, 0.0, 0.0, analyze_bag(bag))
        result.sim_time = result.analysis.t_end
    else:
        result = run_retrying(attempt)
    analysis = analyze_bag(result.bag, apex_set_point=ONE_BALL_SET_POINT
                           if robot == 'buehgler' else None)
    ball = analysis.balls.get(0)
    observers = [o for o in analysis.observer if o.in_flight_position_rms is not None]
    observer = max(observers, key=lambda o: o.in_flight_samples, default=None)
    apex = wall_rms = None
    if robot == 'buehgler' and ball is not None:
        apex = apex_stats(ball.apexes, ONE_BALL_SET_POINT, skip=SKIP_IMPACTS).height_rms_error
    if robot == 'wall_arm' and ball is not None and ball.wall is not None:
        wall_rms = ball.wall.hit_error_rms
    track = tracking_rms(result.bag, robot)
    row = RowScores(
        label, [round(1000 * float(v), 2) for v in track],
        None if observer is None else 1000 * observer.in_flight_position_rms,
        ball.strikes if ball else 0, ball.drops if ball else 0,
        None if apex is None else 100 * apex,
        None if wall_rms is None else (100 * wall_rms[0], 100 * wall_rms[1]),
        result.sim_time, result.wall_time, rig)
    return row, result.bag


def _read_overrides(path: Path) -> list[str]:
    return [line.strip() for line in path.read_text(encoding='utf-8').splitlines()
            if line.strip()]


def _calibrated_overrides(robot: str, rig: Path, restitution: Path | None) -> list[str]:
    """The nodes' parameters from the calibrated files (what a user passes with --param)."""
    arm = str((rig / 'arm_calibrated.yaml').resolve())
    pose = yaml.safe_load((rig / 'cameras.yaml').read_text(encoding='utf-8'))
    pose = pose['stereo_processor']['ros__parameters']['camera_pose']
    law = 'mirror_law' if robot == 'buehgler' else 'wall_law'
    out = [f'torque_controller.datasheet={arm}', f'{law}.datasheet={arm}',
           f'stereo_processor.camera_pose=[{", ".join(repr(float(v)) for v in pose)}]']
    if restitution is not None:
        values = yaml.safe_load(restitution.read_text(encoding='utf-8'))
        values = values['ball_observer']['ros__parameters']
        for name, value in values.items():
            out.append(f'ball_observer.{name}={value}')
            if robot == 'wall_arm':
                out.append(f'wall_law.{name}={value}')
        if robot == 'buehgler' and 'restitution' in values:
            from juggler_control.mirror_law import kappa0_for_restitution
            out.append(f'mirror_law.kappa0={kappa0_for_restitution(values["restitution"])}')
    return list(dict.fromkeys(out))


def write_truth_files(robot: str, rig: Path) -> Path:
    """The control experiment's files: what a perfect calibration would write, read from the
    simulated rig itself (``perturb``'s arm_truth.yaml, the camera pair the overrides move, the
    restitutions the simulator is set to) in the calibrated files' formats, in ``rig/truth``.
    A run with them separates what calibration misses from what the perturbed rig costs anyway."""
    from juggler_bringup.calibrate import _camera_to_world, _simulated_rig, read_sim_overrides
    from juggler_sim.scene import SceneOptions
    from juggler_sim.stereo_geometry import StereoGeometry
    from juggler_vision.camera_registration import pose_vector

    truth = rig / 'truth'
    truth.mkdir(parents=True, exist_ok=True)
    overrides = read_sim_overrides(rig / 'sim_overrides.txt')
    (truth / 'arm_calibrated.yaml').write_text(
        (rig / 'arm_truth.yaml').read_text(encoding='utf-8'), encoding='utf-8')
    _, scene = _simulated_rig(robot, overrides)
    pose = pose_vector(_camera_to_world(StereoGeometry(scene.stereo_config)))
    (truth / 'cameras.yaml').write_text(yaml.safe_dump(
        {'stereo_processor': {'ros__parameters': {'camera_pose': pose}}},
        default_flow_style=None), encoding='utf-8')
    params = {'restitution': float(overrides['juggler_sim.restitution'])}
    if robot == 'wall_arm':
        params['wall_restitution'] = float(overrides.get('juggler_sim.wall_restitution',
                                                         SceneOptions().wall_restitution))
    (truth / 'restitution.yaml').write_text(yaml.safe_dump(
        {'ball_observer': {'ros__parameters': params}}, default_flow_style=None),
        encoding='utf-8')
    return truth


def prove(robot: str, out: Path, strikes: int, seed: int, log: list[str],
          reuse: bool = False, restitution_strikes: int = 10,
          truth: bool = False, nominal_rig: bool = False) -> list[RowScores]:
    """Steps 1-6 of the module docstring for one robot; the rows nominal / calibrated (and, with
    ``truth``, the control row: the same run with the rig's true files, :func:`write_truth_files`;
    with ``nominal_rig``, the reference: the nominal files on the simulator they describe).
    ``reuse``: keep the files and bags an earlier proof in ``out`` left."""
    from juggler_bringup.calibrate import main as calibrate

    rig = out / robot / 'rig'
    runs = out / robot

    def step(what: str, argv: list[str], output: Path) -> None:
        if reuse and output.is_file():
            print(f'{robot}: reusing {output}', flush=True)
            return
        wall0 = time.monotonic()
        code = calibrate(argv)
        log.append(f'{robot}: calibrate {what}: {time.monotonic() - wall0:.0f} s wall')
        print(log[-1], flush=True)
        if code != 0:
            raise RuntimeError(f'juggler calibrate {" ".join(argv)} failed (exit code {code})')

    step('perturb', ['perturb', '--robot', robot, '--output-dir', str(rig)],
         rig / 'sim_overrides.txt')
    sim = _read_overrides(rig / 'sim_overrides.txt')
    step('arm', ['arm', '--robot', robot, '--live', '--duration', '8',
                 '--sim-arm', str(rig / 'arm_truth.yaml'), '--output',
                 str(rig / 'arm_calibrated.yaml')], rig / 'arm_calibrated.yaml')
    step('cameras', ['cameras', '--simulate', '--robot', robot, '--sim-overrides',
                     str(rig / 'sim_overrides.txt'), '--datasheet',
                     str(rig / 'arm_calibrated.yaml'), '--output', str(rig / 'cameras.yaml')],
         rig / 'cameras.yaml')
    nominal, _ = juggle(robot, 'nominal', sim, runs, strikes, seed, reuse)
    partial = _calibrated_overrides(robot, rig, None)
    _, bag = juggle(robot, 'restitution_run', sim + partial, runs, restitution_strikes, seed,
                    reuse)
    step('restitution', ['restitution', str(bag), '--robot', robot, '--output',
                         str(rig / 'restitution.yaml')], rig / 'restitution.yaml')
    full = _calibrated_overrides(robot, rig, rig / 'restitution.yaml')
    (rig / 'calibrated_overrides.txt').write_text('\n'.join(full) + '\n', encoding='utf-8')
    calibrated, _ = juggle(robot, 'calibrated', sim + full, runs, strikes, seed, reuse)
    rows = [nominal, calibrated]
    if nominal_rig:
        rows.insert(0, juggle(robot, 'nominal_rig', [], runs, strikes, seed, reuse,
                              rig='nominal')[0])
    if truth:
        rows.append(truth_row(robot, out, strikes, seed, reuse))
    return rows


def truth_row(robot: str, out: Path, strikes: int, seed: int, reuse: bool = False) -> RowScores:
    """The control run: the scenario on the perturbed rig of ``out`` with the true files."""
    rig = out / robot / 'rig'
    files = write_truth_files(robot, rig)
    overrides = _calibrated_overrides(robot, files, files / 'restitution.yaml')
    row, _ = juggle(robot, 'truth', _read_overrides(rig / 'sim_overrides.txt') + overrides,
                    out / robot, strikes, seed, reuse)
    return row


def _cell(value, fmt: str) -> str:
    if value is None:
        return '-'
    if isinstance(value, tuple):
        return '(' + ', '.join(format(v, fmt) for v in value) + ')'
    return format(value, fmt)


def table(rows: dict[str, list[RowScores]]) -> list[str]:
    lines = ['| rig, files | tracking RMS per joint (mrad) | observer in flight (mm) | strikes | '
             'drops | one-ball apex RMS (cm) | wall hit RMS x, y (cm) | sim s | wall s |',
             '|---|---|---|---|---|---|---|---|---|']
    for robot, pair in rows.items():
        for r in pair:
            label = 'nominal files' if r.rig == 'nominal' else r.label
            lines.append(f'| {SCENARIOS[robot]}, {r.rig}, {label} | {r.tracking_mrad} | '
                         f'{_cell(r.observer_mm, ".2f")} | {r.strikes} | {r.drops} | '
                         f'{_cell(r.apex_rms_cm, ".2f")} | {_cell(r.wall_hit_rms_cm, ".2f")} | '
                         f'{r.sim_s:.1f} | {r.wall_s:.0f} |')
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='juggler calibrate proof', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--out', type=Path, default=Path('runs/calibration_proof'))
    parser.add_argument('--robot', choices=tuple(SCENARIOS), nargs='+',
                        default=list(SCENARIOS))
    parser.add_argument('--strikes', type=int, default=30,
                        help='striker impacts per run (wall: wall hits) (30)')
    parser.add_argument('--restitution-strikes', type=int, default=10,
                        help='striker impacts of the restitution calibration run (10)')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--truth', action='store_true',
                        help='a third row per robot: the same run with the rig\'s true files '
                             '(arm_truth.yaml, the cameras\' true pose, the set restitutions)')
    parser.add_argument('--nominal-rig', action='store_true',
                        help='a reference row per robot: the nominal files on the nominal '
                             '(unperturbed) simulator, what the calibrated row should match')
    parser.add_argument('--reuse', action='store_true',
                        help='keep the calibrated files and complete bags of an earlier proof')
    args = parser.parse_args(argv)
    out = args.out.resolve()
    wall0, cpu0 = time.monotonic(), time.process_time()
    log: list[str] = []
    rows = {robot: prove(robot, out, args.strikes, args.seed, log, args.reuse,
                         args.restitution_strikes, args.truth, args.nominal_rig)
            for robot in args.robot}
    lines = table(rows)
    lines.append('')
    lines += log
    lines.append(f'total {time.monotonic() - wall0:.0f} s wall ({time.process_time() - cpu0:.0f} '
                 f's CPU in this process; the graph runs in their own)')
    (out / 'table.md').write_text('\n'.join(lines) + '\n', encoding='utf-8')
    print('\n'.join(lines))
    return 0


__all__ = ['RowScores', 'main', 'prove', 'table', 'tracking_rms', 'truth_row',
           'write_truth_files']
