"""`juggler run --record BAG --record-topics ...`: the recorder command it builds, and what the bag
remembers about a wall run."""

from __future__ import annotations

from pathlib import Path

from juggler_bringup import scenario as scenarios
from juggler_bringup.cli import build_parser, recorder_command, run_custom_data


def _params(cmd: list[str]) -> list[str]:
    return [cmd[k + 1] for k, arg in enumerate(cmd) if arg == '-p']


def test_record_topics_narrow_the_recorder() -> None:
    args = build_parser().parse_args(['run', 'wall', '--record', 'runs/x', '--record-topics',
                                      '/joint_states', '/sim/impacts'])
    assert args.record_topics == ['/joint_states', '/sim/impacts']
    params = _params(recorder_command(Path('runs/x'), {}, args.record_topics))
    assert 'all:=false' in params and "topics:=['/joint_states', '/sim/impacts']" in params
    assert 'all:=true' in _params(recorder_command(Path('runs/x'), {}))
    assert build_parser().parse_args(['run', 'wall']).record_topics is None


def test_wall_run_records_its_targets() -> None:
    data = run_custom_data(scenarios.load('wall'))
    assert data['apex_set_point'] == '0.8' and data['wall_target'] == '0.65,-0.25'
    assert run_custom_data(scenarios.load('one_ball'))['apex_set_point'].count(',') == 2
