"""The REST + WebSocket API of ``taskstack serve`` (FastAPI): :func:`create_app`.

Routers:
:mod:`~taskstack.server.api.routes_session` (health, presets, simulation control, telemetry),
:mod:`~taskstack.server.api.routes_stack` (stack edits, solver settings),
:mod:`~taskstack.server.api.routes_solve` (stateless solve).
Models: :mod:`~taskstack.server.api.models`; errors:
:mod:`~taskstack.server.api.errors`.
"""

from taskstack.server.api.app import create_app

__all__ = ["create_app"]
