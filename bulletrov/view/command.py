"""``bulletrov view RUN_DIR`` and the ``--view`` of ``bulletrov run``: the checks before a view starts
(viser installed, who can connect) and the lines they print."""

from __future__ import annotations

import ipaddress
import sys
from typing import Any

from bulletrov.errors import ConfigError

INSTALL_HINT = "the view needs viser: pip install 'bulletrov[view]'"


def require_viser(option: str | None = None) -> None:
    """ConfigError (one line: how to install it) when viser is not installed."""
    try:
        import viser  # noqa: F401
    except ImportError:
        raise ConfigError(INSTALL_HINT, "command line" if option else None, option) from None


def is_loopback(host: str) -> bool:
    """Whether ``host`` is this machine only (127.0.0.0/8, ::1, localhost)."""
    if host.strip().lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def check_bind(host: str, port: int) -> None:
    """ConfigError (one line) when ``host`` is not an address of this machine to listen on (viser would
    otherwise retry port after port), or ``port`` is taken."""
    import socket

    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except (socket.gaierror, UnicodeError) as e:
        raise ConfigError(f"cannot listen on {host!r}: {e}", "command line", "--host") from None
    family, kind, proto, _, addr = infos[0]
    with socket.socket(family, kind, proto) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(addr)
        except OSError as e:
            key = "--port" if e.errno in (98, 48) else "--host"  # EADDRINUSE (Linux, macOS)
            raise ConfigError(f"cannot listen on {host}:{port}: {e.strerror}", "command line", key) from None


def warn_host(host: str, port: int) -> None:
    """One line on stderr when the view listens beyond this machine."""
    if not is_loopback(host):
        who = "every machine that can reach this one" if host in ("0.0.0.0", "::", "") else f"anyone who can reach {host}"
        print(f"bulletrov: the view listens on {host}:{port}: {who} can now connect to it, without a password",
              file=sys.stderr)


def announce(viewer: Any, what: str) -> None:
    print(f"{what}: {viewer.url} (Ctrl-C to stop)", flush=True)
    warn_host(viewer.host, viewer.server.get_port())


def cmd_view(args: Any) -> int:
    """Serve the replay of a finished run folder until Ctrl-C."""
    require_viser()
    check_bind(args.host, args.port)
    from bulletrov.view.build import replay
    from bulletrov.view.server import serve_forever

    viewer = replay(args.run_dir, host=args.host, port=args.port)
    announce(viewer, f"view of {args.run_dir}")
    serve_forever(viewer)
    return 0


def start_live_view(args: Any, scenario: Any, per_vehicle: dict[str, list[Any]]) -> Any:
    """``--view`` of ``bulletrov run`` / ``ros``: the live view's server started (its URL printed) and
    its observers added to each vehicle's; None without ``--view``."""
    if not getattr(args, "view", False):
        return None
    require_viser("--view")
    check_bind(args.host, args.port)
    from bulletrov.view.build import live

    viewer, observers = live(scenario, host=args.host, port=args.port)
    for name, obs in observers.items():
        per_vehicle[name].append(obs)
    announce(viewer, "live view")
    return viewer


def keep_open(viewer: Any) -> None:
    """After the run: the view stays open until Ctrl-C."""
    from bulletrov.view.server import serve_forever

    print("the run has ended; the view stays open until Ctrl-C", file=sys.stderr, flush=True)
    serve_forever(viewer)
