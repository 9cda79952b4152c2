"""The one Fast DDS profile: transports per variant, the recovery timing only when asked for."""

import xml.etree.ElementTree as ET

import pytest

from juggler_interfaces.dds_profile import HEARTBEAT_PERIOD_S, profile_xml

NS = {'p': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}


def _root(**kwargs) -> ET.Element:
    return ET.fromstring(profile_xml(**kwargs))


def test_single_host_has_shared_memory_and_udp_hosts_udp_only():
    types = [t.text for t in _root().iterfind('.//p:transport_descriptor/p:type', NS)]
    assert types == ['SHM', 'UDPv4']
    used = [t.text for t in _root(udp_only=True).iterfind('.//p:userTransports/p:transport_id',
                                                          NS)]
    assert used == ['juggler_udp']


def test_fast_recovery_sets_heartbeat_and_lease_default_leaves_fast_dds_timing():
    fast = _root(recovery='fast')
    period = fast.find('.//p:data_writer/p:times/p:heartbeatPeriod', NS)
    assert int(period.find('p:sec', NS).text) + int(period.find('p:nanosec', NS).text) * 1e-9 \
        == pytest.approx(HEARTBEAT_PERIOD_S)
    assert fast.find('.//p:discovery_config/p:leaseDuration', NS) is not None
    default = _root(recovery='default')
    assert default.find('.//p:data_writer', NS) is None
    assert default.find('.//p:discovery_config', NS) is None


def test_unknown_recovery_is_refused_naming_the_choices():
    with pytest.raises(ValueError, match="JUGGLER_DDS_RECOVERY='slow'.*'fast', 'default'"):
        profile_xml(recovery='slow')
