"""Addresses of a cell's real devices: ``kst://HOST:PORT``, ``tim://HOST:PORT``, ``udp://BIND:PORT``.

A cell file (and ``safecobot run --robot/--scanner/--imus``) names each real device by one address:

=============  =====================================  ======================  ============
scheme         device                                 host is                 default port
=============  =====================================  ======================  ============
``kst://``     the iiwa's KST server (MatlabToolbox-  the robot controller    30001
               Server on the Sunrise cabinet)         (KONI: 172.31.1.147)
``tim://``     a SICK TiM5xx laser scanner (CoLa)     the scanner             2112
                                                      (factory: 192.168.0.1)
``udp://``     the IMU stream (``docs/imu-stream``)   the address this PC     5005
                                                      listens on (0.0.0.0:
                                                      every interface)
=============  =====================================  ======================  ============

The port may be left out (the default above); an IPv6 address is written in brackets
(``kst://[fd00::2]:30001``). A value that is not such an address raises
:class:`~safecobot.errors.ConfigurationError` naming the value and the accepted form.
"""

from __future__ import annotations

import ipaddress
import re
from dataclasses import dataclass

from ..errors import ConfigurationError

#: Scheme -> (device, default port, example) of every device address.
SCHEMES = {
    "kst": ("the robot's KST server", 30001, "kst://172.31.1.147:30001"),
    "tim": ("a SICK TiM laser scanner", 2112, "tim://192.168.0.1:2112"),
    "udp": ("the IMU stream (address to listen on)", 5005, "udp://0.0.0.0:5005"),
}

#: A host name: letters, digits, dots, hyphens and underscores (RFC 1123 names, IPv4 addresses).
_HOST_NAME = re.compile(r"^[A-Za-z0-9_]([A-Za-z0-9_.-]*[A-Za-z0-9_])?$")
_IPV6 = re.compile(r"^[0-9A-Fa-f:.]+(%[A-Za-z0-9_.-]+)?$")


@dataclass(frozen=True)
class DeviceAddress:
    """A parsed device address.

    Attributes
    ----------
    scheme : str
        ``"kst"``, ``"tim"`` or ``"udp"``.
    host : str
        Host name or IP address (IPv6 without brackets).
    port : int
        1..65535.
    """

    scheme: str
    host: str
    port: int

    def __str__(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"{self.scheme}://{host}:{self.port}"


def accepted_form(scheme: str) -> str:
    """How an address of ``scheme`` is written, with an example (for messages)."""
    what, port, example = SCHEMES[scheme]
    host = "BIND" if scheme == "udp" else "HOST"
    return f"{scheme}://{host}[:PORT] ({what}; port {port} if omitted), e.g. {example}"


def parse_address(text: object, scheme: str, where: str = "") -> DeviceAddress:
    """Parse ``text`` as an address of ``scheme`` (``"kst"``, ``"tim"`` or ``"udp"``).

    Parameters
    ----------
    text : str
        E.g. ``"kst://172.31.1.147:30001"``, ``"tim://192.168.0.1"``, ``"udp://0.0.0.0:5005"``.
    scheme : str
        The scheme the value must have.
    where : str
        What the value is (a cell-file key such as ``"scanner.device"``, an option such as
        ``"--robot"``), put in front of the message.

    Raises
    ------
    ConfigurationError
        ``text`` is not a string, has another scheme, no host, a malformed host or a port outside
        1..65535; the message names the value and the accepted form.
    """
    if scheme not in SCHEMES:
        raise ConfigurationError(f"unknown device scheme {scheme!r}; known: {', '.join(SCHEMES)}")
    prefix = f"{where}: " if where else ""

    def bad(why: str) -> ConfigurationError:
        return ConfigurationError(f"{prefix}{text!r} {why}; expected {accepted_form(scheme)}")

    if not isinstance(text, str):
        raise bad(f"is a {type(text).__name__}, not an address")
    value = text.strip()
    head, sep, rest = value.partition("://")
    if not sep:
        raise bad(f"has no scheme (write {scheme}://...)")
    if head.lower() != scheme:
        raise bad(f"is a {head}:// address")
    if not rest or "/" in rest or "?" in rest or "@" in rest:
        raise bad("is not HOST[:PORT]" if rest else "has no host")
    port_text: str | None = None
    if rest.startswith("["):
        host, closed, tail = rest[1:].partition("]")
        if not closed or (tail and not tail.startswith(":")):
            raise bad("has a malformed [IPv6] host")
        if not _IPV6.match(host) or ":" not in host:
            raise bad(f"has a malformed IPv6 address [{host}]")
        port_text = tail[1:] if tail else None
    else:
        host, colon, port_part = rest.rpartition(":")
        if not colon:
            host = rest
        else:
            port_text = port_part
        if ":" in host:
            raise bad("has an IPv6 host without brackets (write [ADDRESS]:PORT)")
        if not _HOST_NAME.match(host):
            raise bad(f"has a malformed host {host!r}")
    if scheme == "udp" and host != "localhost" and not _is_ip(host):
        raise bad(f"binds to {host!r}: give an IP address of this machine (0.0.0.0: every interface) or localhost")
    default = SCHEMES[scheme][1]
    if port_text is None:
        return DeviceAddress(scheme, host, default)
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise bad(f"has port {port_text!r}, not an integer in 1..65535")
    return DeviceAddress(scheme, host, int(port_text))


def _is_ip(host: str) -> bool:
    try:
        ipaddress.ip_address(host)
    except ValueError:
        return False
    return True


def is_address(text: object) -> bool:
    """True when ``text`` looks like a device address (``SCHEME://...`` with a known scheme)."""
    return isinstance(text, str) and text.strip().partition("://")[0].lower() in SCHEMES and "://" in text


__all__ = ["SCHEMES", "DeviceAddress", "accepted_form", "is_address", "parse_address"]
