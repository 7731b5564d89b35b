"""The env server: ``r2s2r serve`` speaks dm_env_rpc over gRPC, so that clients in other
processes, on other hosts or in other languages create worlds of ``R2S2RGrasp`` or
``R2S2RClutterRemoval`` with the env's keyword arguments as settings, reset them with a seed and
step them with the grasp action. ``gym.make(..., server="HOST:PORT")`` is its Python client.

>>> from r2s2r import serve
>>> with serve.start("127.0.0.1:0") as server:   # port 0: a free port
...     address = server.address
"""

from __future__ import annotations

import os
from collections.abc import Sequence

from r2s2r import _r2s2r, shipped
from r2s2r._r2s2r import Server

#: The core's defaults: address (loopback only), max_worlds_per_connection, max_worlds,
#: max_message_bytes, idle_timeout (s).
DEFAULTS: dict = _r2s2r.serve_defaults()


def start(
    address: str = DEFAULTS["address"],
    *,
    token_file: str | os.PathLike | None = None,
    tls_cert: str | os.PathLike | None = None,
    tls_key: str | os.PathLike | None = None,
    insecure: bool = False,
    allow_paths: Sequence[str | os.PathLike] = (),
    max_worlds_per_connection: int = DEFAULTS["max_worlds_per_connection"],
    max_worlds: int = DEFAULTS["max_worlds"],
    max_message_bytes: int = DEFAULTS["max_message_bytes"],
    idle_timeout: float = DEFAULTS["idle_timeout"],
) -> Server:
    """Starts a server on a thread of the core and returns it (``.address``, ``.wait()``,
    ``.stop()``; a context manager). Clients name the shipped scene set as ``"default"`` and the
    shipped grippers by name; other paths only inside ``allow_paths``. Binding beyond loopback
    needs ``token_file`` (or ``insecure=True``)."""
    return Server(
        address,
        default_scenes=os.fspath(shipped.scenes()),
        grippers=os.fspath(shipped.grippers()),
        allow_paths=[os.fspath(p) for p in allow_paths],
        token_file=None if token_file is None else os.fspath(token_file),
        tls_cert=None if tls_cert is None else os.fspath(tls_cert),
        tls_key=None if tls_key is None else os.fspath(tls_key),
        insecure=bool(insecure),
        max_worlds_per_connection=int(max_worlds_per_connection),
        max_worlds=int(max_worlds),
        max_message_bytes=int(max_message_bytes),
        idle_timeout=float(idle_timeout),
    )


__all__ = ["DEFAULTS", "Server", "start"]
