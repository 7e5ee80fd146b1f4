"""Connecting to a Dask scheduler within a bounded time, before anything is written.

``distributed.Client(timeout=...)`` does not bound a peer that accepts the connection and
then stays silent (dask/distributed#8071): it waits for the handshake forever. A Dask
server sends its handshake (a msgpack map naming ``compression`` and ``pickle-protocol``)
as soon as a connection opens, so a plain socket can check that first, with a deadline.
"""

from __future__ import annotations

import socket
import time

#: Dask's default scheduler port.
DEFAULT_PORT = 8786
#: Keys of the handshake every distributed server sends first.
HANDSHAKE_MARKERS = (b"compression", b"pickle-protocol")
#: Bytes read at most while looking for the handshake.
HANDSHAKE_BYTES = 4096


class SchedulerError(Exception):
    """No usable Dask scheduler at the address (a user or environment error)."""


def parse_address(address: str) -> tuple[str, str, int]:
    """(scheme, host, port) of ``tcp://host:port``, ``host:port`` or ``host``."""
    scheme, separator, rest = address.partition("://")
    if not separator:
        scheme, rest = "tcp", address
    rest = rest.rstrip("/")
    if rest.startswith("["):  # [IPv6]:port
        host, _, tail = rest[1:].partition("]")
        port_text = tail.removeprefix(":")
    else:
        host, _, port_text = rest.partition(":")
    port_text = port_text or str(DEFAULT_PORT)
    try:
        port = int(port_text)
    except ValueError:
        raise SchedulerError(f"--scheduler {address}: {port_text!r} is not a port number") from None
    if not host or not 0 < port < 65536:
        raise SchedulerError(f"--scheduler {address}: expected tcp://HOST:PORT")
    return scheme, host, port


def check_handshake(address: str, timeout: float) -> None:
    """Raise ``SchedulerError`` unless a Dask server at ``address`` sends its handshake
    within ``timeout`` seconds (TCP only; other schemes get a connection check)."""
    scheme, host, port = parse_address(address)
    deadline = time.monotonic() + timeout
    try:
        connection = socket.create_connection((host, port), timeout=timeout)
    except TimeoutError:
        raise SchedulerError(
            f"no Dask scheduler at {address}: no connection within {timeout:g} s "
            "(--connect-timeout)"
        ) from None
    except OSError as error:
        raise SchedulerError(f"no Dask scheduler at {address}: {error.strerror or error}") from None
    with connection:
        if scheme != "tcp":  # TLS and websocket peers wait for the client to speak first
            return
        received = b""
        while not any(marker in received for marker in HANDSHAKE_MARKERS):
            remaining = deadline - time.monotonic()
            if remaining <= 0 or len(received) >= HANDSHAKE_BYTES:
                break
            connection.settimeout(remaining)
            try:
                chunk = connection.recv(HANDSHAKE_BYTES)
            except TimeoutError:
                break
            except OSError as error:
                raise SchedulerError(
                    f"{address} dropped the connection: {error.strerror or error}"
                ) from None
            if not chunk:
                raise SchedulerError(f"{address} closed the connection without a Dask handshake")
            received += chunk
        else:
            return
    what = "answered something else" if received else "sent nothing"
    raise SchedulerError(
        f"{address} is not a Dask scheduler, or it hangs: it accepted a connection but "
        f"{what} within {timeout:g} s (--connect-timeout)"
    )


def connect_client(address: str, timeout: float):
    """A ``distributed.Client`` of the scheduler at ``address``, checked first.

    Raises:
        SchedulerError: the dask extra is missing, or no scheduler answered in time.
    """
    try:
        from distributed import Client
    except ImportError:
        raise SchedulerError(
            "--scheduler needs the optional dask extra: pip install 'oscar-testbed[dask]'"
        ) from None
    check_handshake(address, timeout)
    try:
        return Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as error:
        raise SchedulerError(
            f"cannot connect to the Dask scheduler at {address}: {error}"
        ) from None
