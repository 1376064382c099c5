"""The viewer's exposure on the network: loopback addresses and the warning for others.

A viewer served on an address other machines can reach shows its scene to anyone
who can reach the port, without authentication;
:class:`~parallel_adaptive.viewer.viewer.Viewer` then warns with
:class:`NetworkExposureWarning`.
"""

from __future__ import annotations

import ipaddress
import socket


class NetworkExposureWarning(UserWarning):
    """The viewer serves on an address other machines can reach, without authentication."""


def is_loopback(host: str) -> bool:
    """Whether ``host`` is reachable from this machine only (127.0.0.0/8, ::1, localhost).

    A name is resolved: it is loopback when every address it has is.
    """
    try:
        addresses = [ipaddress.ip_address(host)]
    except ValueError:
        try:
            addresses = [ipaddress.ip_address(info[4][0].split("%")[0]) for info in socket.getaddrinfo(host, None)]
        except (OSError, UnicodeError, ValueError):
            return False
    # an IPv4-mapped IPv6 address (::ffff:127.0.0.1) is loopback when its IPv4 address is
    mapped = [getattr(address, "ipv4_mapped", None) or address for address in addresses]
    return bool(mapped) and all(address.is_loopback for address in mapped)


def exposure_warning(host: str, port: int) -> str:
    """The one-line warning of a viewer served on a non-loopback address."""
    return (f"the viewer on {host}:{port} is reachable from the network without authentication: anyone who "
            "can reach the port sees the scene; serve on 127.0.0.1 (the default) and use an SSH tunnel to "
            "watch from another machine")
