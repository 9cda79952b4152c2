"""The ball observer as a real process: its contact duration is a parameter a rig sets, and a
value that is no contact time stops the node with an error naming it."""

from __future__ import annotations

import subprocess

import pytest
from graph_helpers import spin_until
from rcl_interfaces.srv import GetParameters

pytestmark = pytest.mark.integration


@pytest.mark.parametrize('value', [0.0, -0.001, 0.5])
def test_a_contact_duration_that_is_no_contact_time_is_refused_by_name(start_node, value):
    proc = start_node('juggler_vision', 'ball_observer', 'ball_observer',
                      {'contact_duration': value})
    try:
        code = proc.wait(timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail(f'the observer kept running with contact_duration {value}')
    assert code != 0
    log = proc.log_path.read_text()
    assert 'contact_duration must be in (0, 0.02] s' in log, log[-2000:]


def test_a_rigs_contact_duration_is_taken(start_node, rclpy_node):
    proc = start_node('juggler_vision', 'ball_observer', 'ball_observer',
                      {'contact_duration': 0.0005})
    client = rclpy_node.create_client(GetParameters, '/ball_observer/get_parameters')
    assert spin_until(rclpy_node, client.service_is_ready, 60), 'the observer did not come up'
    future = client.call_async(GetParameters.Request(names=['contact_duration']))
    assert spin_until(rclpy_node, future.done, 30), 'no answer from the observer'
    assert future.result().values[0].double_value == 0.0005
    assert proc.poll() is None, 'the observer died'
