"""The REST + WebSocket API of ``taskstack serve`` (FastAPI): :func:`create_app`.

Routers: :mod:`~server.api.routes_session` (health, presets, simulation control, telemetry),
:mod:`~server.api.routes_stack` (stack edits, solver settings),
:mod:`~server.api.routes_solve` (stateless solve). Models: :mod:`~server.api.models`; errors:
:mod:`~server.api.errors`.
"""

from server.api.app import create_app

__all__ = ["create_app"]
