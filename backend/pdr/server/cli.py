"""``pdr serve``: run the server under uvicorn.

Wire it into the ``pdr`` command with ``pdr.server.cli.add_parser(subparsers)``. Deployment
settings come from ``PDR_*`` environment variables (:class:`~.config.ServerConfig`); the
options override the three most used. Without ``PDR_OPERATOR_TOKEN`` a token is generated
and printed: it is needed for every action that changes something.
"""

from __future__ import annotations

import argparse
import logging
import socket
import sys
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from .. import argtypes


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``serve`` on an ``argparse`` sub-parsers object."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "serve", help="run the replay and monitoring server (API, WebSocket, dashboard)",
        description="Run the server. Settings come from PDR_* environment variables "
        "(PDR_DATA_DIR, PDR_OPERATOR_TOKEN, PDR_CORS_ORIGINS, ...); these options override "
        "them.")
    p.add_argument("--host", help="interface to listen on (default 127.0.0.1, or PDR_HOST)")
    p.add_argument("--port", type=argtypes.whole_number(0, 65535, "a TCP port"),
                   help="TCP port (default 8000, or PDR_PORT; 0: any free port)")
    p.add_argument("--data", type=Path, help="data folder: database, recordings, maps "
                   "(default ./pdr-data, or PDR_DATA_DIR)")
    p.add_argument("--log-level", default="info",
                   choices=("critical", "error", "warning", "info", "debug"),
                   help="how much the server logs")
    p.set_defaults(func=cmd_serve)
    return p


def cmd_serve(args: argparse.Namespace) -> int:
    """Build the config, print the token if it was generated, run uvicorn until stopped."""
    import uvicorn

    from .app import create_app
    from .config import ServerConfig

    overrides = {key: value for key, value in (("host", args.host), ("port", args.port),
                                               ("data_dir", args.data)) if value is not None}
    try:
        config, generated = ServerConfig(**overrides).with_token()
    except ValidationError as error:
        problem = error.errors()[0]
        where = ".".join(str(p) for p in problem["loc"])
        print(f"pdr: error: PDR_{where.upper()}: {problem['msg']}", file=sys.stderr)
        return 2
    try:  # before anything is made: a port in use leaves no data folder behind
        listening = listen(config.host, config.port)
    except OSError as error:
        print(f"pdr: error: cannot listen on {config.host}:{config.port}: "
              f"{error.strerror or error}", file=sys.stderr)
        return 2
    if generated:
        print(f"operator token (set PDR_OPERATOR_TOKEN to choose one): {config.token()}",
              flush=True)
    logging.basicConfig(level=args.log_level.upper(), format="%(levelname)s %(name)s: "
                        "%(message)s")
    app = create_app(config)
    port = listening.getsockname()[1]  # the one chosen, for port 0
    print(f"serving on http://{config.host}:{port} (data in {config.data_dir})", flush=True)
    server = uvicorn.Server(uvicorn.Config(
        app, host=config.host, port=port, log_level=args.log_level,
        ws_max_size=config.max_ws_message_bytes, ws_per_message_deflate=config.ws_compression,
        ws_ping_interval=20.0, ws_ping_timeout=20.0, timeout_graceful_shutdown=5))
    server.run(sockets=[listening])
    return 0


def listen(host: str, port: int) -> socket.socket:
    """A TCP socket bound to ``host:port`` (IPv4 or IPv6, as the host resolves); OSError
    when the port is taken or the host is no address of this machine."""
    family, _, _, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
    sock = socket.socket(family, socket.SOCK_STREAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
    except OSError:
        sock.close()
        raise
    sock.set_inheritable(True)
    return sock


def main(argv: list[str] | None = None) -> int:
    """``python -m pdr.server.cli`` runs ``serve`` alone (until the lead wires it in)."""
    parser = argparse.ArgumentParser(prog="pdr")
    add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["serve", *(sys.argv[1:] if argv is None else argv)])
    code: int = args.func(args)
    return code


if __name__ == "__main__":
    sys.exit(main())
