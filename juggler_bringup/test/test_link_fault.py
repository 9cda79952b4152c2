"""link_fault's packet-loss rules (nftables script text; applying them needs root and a run)."""

import pytest

from juggler_bringup.link_fault import LOSS_TABLE, loss_rules


def test_loss_drops_the_share_each_way_on_the_hosts_link():
    rules = loss_rules(5.0)
    assert f'table inet {LOSS_TABLE}' in rules
    assert rules.count('numgen random mod 1000 < 50 counter drop') == 2
    assert 'iifname "eth0"' in rules and 'oifname "eth0"' in rules


def test_full_loss_drops_everything_and_bad_shares_are_refused():
    assert 'numgen' not in loss_rules(100.0) and loss_rules(100.0).count('counter drop') == 2
    for bad in (0.0, -1.0, 101.0):
        with pytest.raises(ValueError, match='loss percent'):
            loss_rules(bad)
