"""The FastAPI application of ``taskstack serve``: :func:`create_app`."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from fastapi import FastAPI
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html
from fastapi.openapi.utils import get_openapi
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles
from taskstack.hlp.document import ProblemDocument
from taskstack.server.api import (
    routes_debug,
    routes_joints,
    routes_record,
    routes_robot,
    routes_scene,
    routes_session,
    routes_share,
    routes_solve,
    routes_stack,
)
from taskstack.server.api.body_deadline import BodyDeadline
from taskstack.server.api.errors import BodyGuard, install_error_handlers
from taskstack.server.api.solve_pool import SolveLanes
from taskstack.server.api.ws_models import message_schemas
from taskstack.server.live import LiveClient

# `npm run build` in webui/ writes the page (and the docs' assets, vendor/) into this package.
PACKAGE_WEB_DIR = Path(__file__).resolve().parents[1] / "web"
WEBUI_ENV = "TASKSTACK_WEBUI_DIST"
SWAGGER_UI = "/vendor/swagger-ui"  # URL folders inside the built page
REDOC = "/vendor/redoc"
# The docs pages load nothing from another host (ReDoc's sidebar logo would come from its CDN).
DOCS_CSP = "default-src 'self' 'unsafe-inline' data: blob:"

_ROOT_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>Taskstack</title></head>
<body style="font-family: sans-serif; max-width: 40em; margin: 3em auto">
<h1>Taskstack</h1>
<p>The live session runs the preset <b>{preset}</b>.</p>
<ul>
<li><a href="/docs">REST API (OpenAPI, interactive)</a></li>
<li>{viser}</li>
<li>Telemetry stream: <code>ws://&lt;host&gt;/ws/telemetry</code></li>
</ul>
<p>The web UI is not built: <code>make webui</code> builds it.</p>
</body></html>
"""

_DOCS_NOT_BUILT = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>Taskstack API</title></head>
<body style="font-family: sans-serif; max-width: 40em; margin: 3em auto">
<p>The API documentation pages come with the built web UI (<code>make webui</code>).
The schema itself: <a href="/openapi.json">/openapi.json</a>.</p>
</body></html>
"""


DESCRIPTION = """Live task-stack session: stack editing, solver settings, simulation control,
telemetry, and a stateless hierarchical-LP solve (`POST /api/solve`, as `taskstack solve`).

Every error is `{"message", "detail": [{"field", "msg", "loc", "type"}]}`; `field` names the
offending field (`body.levels.1.gamma`, `path.name`, `stack.levels.0` for the resulting stack).

The simulation and its solver run in a process of their own: requests, the WebSocket and
the 3D scene are answered from the latest telemetry and never wait for a step. An edit is
compiled and checked by that process and answered once the new stack is in force (its
`version` is in the reply); if the simulation does not answer within 2 s the reply is 503
with `Retry-After`.

**WebSocket `/ws/telemetry`**: one JSON text message per 1/30 s (schema: the component
`TelemetryMessage`), the latest control step downsampled: `type` ("telemetry"), `loop_late` /
`late_s` (no step reported for that long: the values are the last known), `running`, `preset`,
`version` (stack; re-fetch `GET /api/stack` when it changes), `generation` (preset switches),
`paused`, `step`, `t` [s], `ts` [s], `segment`, `events` (since the previous message), `failures`,
`realtime_factor`, `levels`, `violations` (per level, task units), `joints_actuated`, `status`,
`ok`, `solver_time_s`, `solve_wall_time_s`, `solves`, `verification`, `control_time_s`,
`step_time_s`, `step_gap_s` (longest wall time between two steps since the previous message),
`speed`, `progress`, `progress_rate`, `distances` [m], `hard_violation`, `joint_limit_violation`
[rad], `q` [rad], `qdot_cmd`, `qdot_meas` [rad/s] (robot joint order: `joints`, the joint names),
`fallback` (the safe stop that acted: none, hard_level, brake), `conflict` (an infeasible hard
level by task and joint), `stack_version` (the stack the step ran), `epoch` (grows at every
reset and preset switch), `failure_counts` (failed steps per status and fallback: last minute,
since the server, since the session; the last failures), `applied` (every applied command's
hard-row figure per fallback), and `ghost` (the same fields plus its solver) when the ghost
robot runs. Non-finite numbers are `null`.
"""


def webui_dist() -> Path | None:
    """The built web UI: ``$TASKSTACK_WEBUI_DIST``, else the package's ``web/`` folder."""
    env = os.environ.get(WEBUI_ENV)
    path = Path(env) if env else PACKAGE_WEB_DIR
    return path if (path / "index.html").is_file() else None


def create_app(
    *,
    live: LiveClient,
    viser_url: str | None = None,
    static_dir: Path | None = None,
    scene: Any = None,
    test_hooks: bool = False,
) -> FastAPI:
    """The API around ``live`` (whose lifetime the caller owns).

    Args:
        live: the live session every endpoint acts on.
        viser_url: URL of the Viser scene (shown by ``/`` and ``/api/health``).
        static_dir: a built web UI to serve at ``/`` (default: :func:`webui_dist`).
        scene: the 3D scene (``/api/health`` reports its frame rate).
        test_hooks: add ``POST /api/debug/stall`` (tests make the loop's next step slow).
    """
    app = FastAPI(
        title="Taskstack",
        version="0.1.0",
        description=DESCRIPTION,
        docs_url=None,  # served by _install_docs from the built page, not from a CDN
        redoc_url=None,
    )
    app.state.live = live
    app.state.viser_url = viser_url
    app.state.scene = scene
    app.state.solve_pool = SolveLanes()
    install_error_handlers(app)
    app.add_middleware(BodyGuard)
    app.add_middleware(BodyDeadline)  # outermost: the deadline covers BodyGuard's read too
    for module in (routes_session, routes_stack, routes_solve):
        app.include_router(module.router)
    app.include_router(routes_robot.router)
    app.include_router(routes_joints.router)
    app.include_router(routes_share.router)
    app.include_router(routes_record.router)
    app.include_router(routes_scene.router)
    if test_hooks:
        app.include_router(routes_debug.router)
    _install_openapi(app)
    static = static_dir or webui_dist()
    _install_docs(app, static)  # before the page's mount at "/", which answers every path
    if static is not None:
        app.mount("/", StaticFiles(directory=static, html=True), name="webui")
    else:

        @app.get("/", include_in_schema=False)
        def root() -> HTMLResponse:
            viser = f'<a href="{viser_url}">3D scene (Viser)</a>' if viser_url else "3D scene: off"
            return HTMLResponse(_ROOT_PAGE.format(preset=live.status().preset, viser=viser))

    app.openapi()  # built now, not by the first request
    return app


def _install_docs(app: FastAPI, static: Path | None) -> None:
    """``/docs`` (Swagger UI) and ``/redoc`` (ReDoc) on the assets in ``static``'s vendor/."""
    built = static is not None and (static / SWAGGER_UI[1:] / "swagger-ui-bundle.js").is_file()

    @app.get("/docs", include_in_schema=False)
    def swagger_ui() -> HTMLResponse:
        if not built:
            return HTMLResponse(_DOCS_NOT_BUILT)
        page = get_swagger_ui_html(
            openapi_url=app.openapi_url or "/openapi.json",
            title=f"{app.title} - Swagger UI",
            swagger_js_url=f"{SWAGGER_UI}/swagger-ui-bundle.js",
            swagger_css_url=f"{SWAGGER_UI}/swagger-ui.css",
            swagger_favicon_url=f"{SWAGGER_UI}/favicon-32x32.png",
            swagger_ui_parameters={"validatorUrl": None},  # no badge from validator.swagger.io
        )
        page.headers["Content-Security-Policy"] = DOCS_CSP
        return page

    @app.get("/redoc", include_in_schema=False)
    def redoc() -> HTMLResponse:
        if not built:
            return HTMLResponse(_DOCS_NOT_BUILT)
        page = get_redoc_html(
            openapi_url=app.openapi_url or "/openapi.json",
            title=f"{app.title} - ReDoc",
            redoc_js_url=f"{REDOC}/redoc.standalone.js",
            redoc_favicon_url=f"{SWAGGER_UI}/favicon-32x32.png",
            with_google_fonts=False,
        )
        page.headers["Content-Security-Policy"] = DOCS_CSP
        return page


def _install_openapi(app: FastAPI) -> None:
    """Add :class:`ProblemDocument` (the raw body of ``/api/solve``) to the components."""

    def custom_openapi() -> dict:
        if app.openapi_schema is None:
            schema = get_openapi(
                title=app.title,
                version=app.version,
                description=app.description,
                routes=app.routes,
            )
            doc = ProblemDocument.model_json_schema(ref_template="#/components/schemas/{model}")
            comps = schema.setdefault("components", {}).setdefault("schemas", {})
            comps.update(doc.pop("$defs", {}))
            comps["ProblemDocument"] = doc
            comps.update(message_schemas())  # the WebSocket message (no route to carry it)
            app.openapi_schema = schema
        return app.openapi_schema

    app.openapi = custom_openapi  # type: ignore[method-assign]
