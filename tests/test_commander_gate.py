"""One commander: the first (or the named) commander id is admitted, every other one counted."""

from __future__ import annotations

from juggler_interfaces.commander_gate import CommanderGate, Endpoint


def test_the_first_id_claims_the_arm_and_others_are_refused_and_counted():
    gate = CommanderGate()
    assert gate.admit('/torque_controller')
    assert not gate.admit('/second_commander')
    assert not gate.admit('')
    assert gate.admit('/torque_controller')
    assert not gate.admit('/second_commander')
    assert gate.commander == '/torque_controller'
    assert gate.refused == {'/second_commander': 2, '': 1}


def test_a_named_commander_is_not_claimed_by_whoever_comes_first():
    gate = CommanderGate('/torque_controller')
    assert not gate.admit('/early_bird')
    assert gate.admit('/torque_controller')
    assert gate.refused == {'/early_bird': 1}


def test_publishers_of_other_nodes_are_reported_even_if_they_copy_the_id():
    gate = CommanderGate('/torque_controller')
    mine = [Endpoint('/torque_controller', 'aa'), Endpoint('/torque_controller', 'ab')]
    other = Endpoint('/second_commander', 'bb')
    assert gate.intruders(mine) == []
    assert gate.intruders(mine + [other, other]) == [other]


def test_an_anonymous_commander_leaves_the_graph_check_out():
    gate = CommanderGate()
    gate.admit('')
    assert gate.intruders([Endpoint('/a', '1'), Endpoint('/b', '2')]) == []
