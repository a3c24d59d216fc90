"""Device addresses: every accepted form, and a message naming the value and the form for every other."""

from __future__ import annotations

import pytest

from safecobot.cell.addresses import DeviceAddress, accepted_form, is_address, parse_address
from safecobot.errors import ConfigurationError


@pytest.mark.parametrize(
    ("text", "scheme", "host", "port"),
    [
        ("kst://172.31.1.147:30001", "kst", "172.31.1.147", 30001),
        ("kst://172.31.1.147", "kst", "172.31.1.147", 30001),  # the default port
        ("KST://robot-1.cell.local:30002", "kst", "robot-1.cell.local", 30002),
        ("tim://192.168.0.1", "tim", "192.168.0.1", 2112),
        (" tim://localhost:2113 ", "tim", "localhost", 2113),
        ("udp://0.0.0.0:5005", "udp", "0.0.0.0", 5005),
        ("udp://[::1]:5006", "udp", "::1", 5006),
        ("kst://[fd00::2]", "kst", "fd00::2", 30001),
    ],
)
def test_accepted_forms(text, scheme, host, port):
    a = parse_address(text, scheme)
    assert a == DeviceAddress(scheme, host, port)
    assert parse_address(str(a), scheme) == a  # str() is an accepted form of the same address
    assert is_address(text)


@pytest.mark.parametrize(
    ("text", "scheme", "why"),
    [
        ("172.31.1.147:30001", "kst", "has no scheme"),
        ("tim://192.168.0.1", "kst", "is a tim:// address"),
        ("kst://", "kst", "has no host"),
        ("kst://:30001", "kst", "malformed host ''"),
        ("kst://robot:70000", "kst", "port '70000', not an integer in 1..65535"),
        ("kst://robot:0", "kst", "port '0'"),
        ("kst://robot:", "kst", "port ''"),
        ("kst://robot:30001/path", "kst", "is not HOST[:PORT]"),
        ("kst://fd00::2:30001", "kst", "IPv6 host without brackets"),
        ("kst://[fd00::2", "kst", "malformed [IPv6] host"),
        ("kst://[robot]:1", "kst", "malformed IPv6 address"),
        ("udp://bad host:5005", "udp", "malformed host 'bad host'"),
        (30001, "kst", "is a int, not an address"),
    ],
)
def test_rejected_values_name_the_value_and_the_form(text, scheme, why):
    with pytest.raises(ConfigurationError) as info:
        parse_address(text, scheme, where="robot.device")
    message = str(info.value)
    assert message.startswith(f"robot.device: {text!r}") and why in message
    assert message.endswith(accepted_form(scheme))


def test_the_accepted_form_says_the_default_port_and_an_example():
    assert accepted_form("udp") == (
        "udp://BIND[:PORT] (the IMU stream (address to listen on); port 5005 if omitted), e.g. udp://0.0.0.0:5005"
    )
    with pytest.raises(ConfigurationError, match="unknown device scheme 'http'"):
        parse_address("http://x", "http")
    assert not is_address("twin") and not is_address("sim") and not is_address("http://x")
