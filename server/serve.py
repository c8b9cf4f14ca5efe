"""``taskstack serve``: the live session, the REST/WebSocket API and the Viser scene in one process.

::

    taskstack serve [--preset dual_arm_assembly] [--host 127.0.0.1] [--port 8000]
                    [--viser-port 8080] [--no-scene] [--sessions 1] [--session-idle 300]

The API port is bound here, before uvicorn starts, so a busy port is an error (exit 1) and
``--port 0`` picks a free one; Viser silently moves to the next free port, so its real port is
read back. Both URLs are printed once the API answers (the line ``ready`` follows them).
The simulation loop runs in a child process (``taskstack.server.live.loop``). SIGINT/SIGTERM stop
uvicorn, then the scene, Viser and the loop process (asked to stop, terminated if it does not
within a second); the ports are free when the process exits. ``--sessions N`` (N > 1) runs a
front instead that gives each visitor a child ``serve`` of their own
(:mod:`taskstack.server.sessions`).
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import socket
import sys
import threading
import time
from typing import Any

from taskstack.presets import list_presets

EXIT_OK = 0
EXIT_ERROR = 1


def add_serve_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``serve`` sub-command to ``subparsers`` and return its parser."""
    p = subparsers.add_parser("serve")
    add_serve_arguments(p)
    return p


def add_serve_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``serve``'s arguments to ``p``; ``func`` runs it."""
    p.add_argument("--preset", default="dual_arm_assembly", choices=list_presets())
    p.add_argument("--host", default="127.0.0.1", help="interface of both servers")
    p.add_argument("--port", type=int, default=8000, help="REST API port (0 = any free)")
    p.add_argument("--viser-port", type=int, default=8080, help="Viser port (0 = any free)")
    p.add_argument("--no-scene", action="store_true", help="no Viser server")
    p.add_argument("--paused", action="store_true", help="start with the simulation paused")
    p.add_argument(
        "--sessions",
        type=_positive_int,
        default=1,
        metavar="N",
        help="simulations at once, one per visitor (1: one shared by every visitor)",
    )
    p.add_argument(
        "--session-idle",
        type=_positive_float,
        default=300.0,
        metavar="S",
        help="stop a visitor's simulation after S seconds without a connection",
    )
    # A child of the sessions front: the scene's URL as /api/health reports it (behind the front).
    p.add_argument("--public-viser-url", default=None, help=argparse.SUPPRESS)
    # Tests only: POST /api/debug/stall makes the loop's next step slow.
    p.add_argument("--test-hooks", action="store_true", help=argparse.SUPPRESS)
    p.set_defaults(func=run_serve)


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def _bind(host: str, port: int) -> socket.socket:
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind((host, port))
    sock.listen(128)
    sock.set_inheritable(True)
    return sock


class _StopSignal:
    """SIGINT/SIGTERM handler in force outside uvicorn's own (before it starts, and the one
    uvicorn re-raises to after its graceful shutdown): note the request and stop uvicorn."""

    def __init__(self) -> None:
        self.requested = threading.Event()
        self.server: Any = None

    def __call__(self, signum: int, _frame: Any) -> None:
        self.requested.set()
        if self.server is not None:
            self.server.should_exit = True

    def install(self) -> None:
        self._previous = {sig: signal.signal(sig, self) for sig in (signal.SIGINT, signal.SIGTERM)}

    def restore(self) -> None:
        for sig, handler in getattr(self, "_previous", {}).items():
            signal.signal(sig, handler)


def _url(host: str, port: int) -> str:
    shown = "127.0.0.1" if host in ("0.0.0.0", "") else host
    shown = f"[{shown}]" if ":" in shown else shown
    return f"http://{shown}:{port}"


def run_serve(args: argparse.Namespace) -> int:
    """Run until SIGINT/SIGTERM; returns the exit code (1: the API port cannot be bound)."""
    t0 = time.perf_counter()
    stop = _StopSignal()
    if threading.current_thread() is threading.main_thread():
        stop.install()  # a signal during start-up stops cleanly too
    try:
        if getattr(args, "sessions", 1) > 1:
            from taskstack.server.sessions import run_front

            return run_front(args, stop, t0)
        return _serve(args, stop, t0)
    finally:
        stop.restore()


def _serve(args: argparse.Namespace, stop: _StopSignal, t0: float) -> int:
    import uvicorn
    import viser
    from taskstack.hlp import kernels
    from taskstack.server.api import create_app
    from taskstack.server.live import LiveClient, LoopError
    from taskstack.server.scene import LiveScene

    try:
        sock = _bind(args.host, args.port)
    except OSError as err:
        print(f"taskstack serve: cannot bind {args.host}:{args.port}: {err}", file=sys.stderr)
        return EXIT_ERROR
    api_port = sock.getsockname()[1]
    live = viser_server = scene = app = None
    viser_url = None
    try:
        if kernels.enabled() and not kernels.cached():  # the loop process compiles them
            print("compiling the solver kernels (first run only)…", flush=True)
        try:
            live = LiveClient(args.preset, paused=args.paused, allow_stall=args.test_hooks)
        except LoopError as err:
            print(f"taskstack serve: cannot start the simulation: {err}", file=sys.stderr)
            return EXIT_ERROR
        if not args.no_scene:
            viser_server = viser.ViserServer(host=args.host, port=args.viser_port, verbose=False)
            viser_port = viser_server.get_port()
            viser_url = _url(args.host, viser_port)
            if args.viser_port and viser_port != args.viser_port:
                print(f"note: Viser port {args.viser_port} was busy, using {viser_port}")
            scene = LiveScene(viser_server, live)
        shown_viser = (args.public_viser_url or viser_url) if viser_url else None
        app = create_app(live=live, viser_url=shown_viser, scene=scene,
                         test_hooks=args.test_hooks)  # fmt: skip
        app.state.solve_pool.warm()
        config = uvicorn.Config(app, log_level="warning", lifespan="off")
        server = uvicorn.Server(config)
        stop.server = server
        api_url = _url(args.host, api_port)

        def announce() -> None:
            while not server.started and not server.should_exit:
                time.sleep(0.01)
            if server.started:
                print(f"Taskstack API: {api_url}  (docs: {api_url}/docs)")
                print(f"Viser scene:   {viser_url or 'off'}")
                print(f"ready in {time.perf_counter() - t0:.2f} s  (Ctrl-C stops)", flush=True)

        threading.Thread(target=announce, daemon=True).start()
        # uvicorn catches SIGINT/SIGTERM, shuts down, then re-raises the signal to the handler
        # installed before it (``stop``): the cleanup below then runs.
        if not stop.requested.is_set():
            server.run(sockets=[sock])
    finally:
        if scene is not None:
            scene.stop()
        if viser_server is not None:
            viser_server.stop()
        if live is not None:
            live.stop()
        if app is not None:
            app.state.solve_pool.close()
        with contextlib.suppress(OSError):
            sock.close()
    print("stopped", flush=True)
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    """``python -m taskstack.server.serve`` (the same options as ``taskstack serve``)."""
    parser = argparse.ArgumentParser(prog="taskstack")
    add_serve_parser(parser.add_subparsers(dest="command", required=True))
    return run_serve(parser.parse_args(["serve", *(argv if argv is not None else sys.argv[1:])]))


if __name__ == "__main__":
    sys.exit(main())
