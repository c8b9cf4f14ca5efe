"""The wheel is the product: built, installed with its runtime dependencies only into a fresh
venv, and run from a folder where the repository is not importable.

One module fixture builds and installs once (about a minute, mostly pip); the tests then look
at what the wheel holds, run each CLI command, and fetch what ``taskstack serve`` serves: the
page and its assets, ``/docs`` and ``/redoc`` with theirs (no CDN), the API and the Viser scene.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import zipfile
from dataclasses import dataclass
from pathlib import Path
from queue import Empty, Queue
from urllib.parse import urljoin

import httpx
import pytest

ROOT = Path(__file__).resolve().parents[1]
# What `pip wheel .` reads from a clone (webui/ without node_modules: linked, not copied).
SOURCES = ("setup.py", "pyproject.toml", "README.md", "tasks", "server", "benchmarks")
WEBUI_SOURCES = ("src", "index.html", "package.json", "package-lock.json", "vite.config.ts",
                 "tsconfig.json")  # fmt: skip
BUILD_LEFTOVERS = shutil.ignore_patterns("__pycache__", "*.egg-info")
INSTALL_TIMEOUT = 900.0  # [s] pip resolving and downloading every runtime dependency
STARTUP_TIMEOUT = 90.0  # [s] a loaded machine


@dataclass(frozen=True)
class Installed:
    """The built wheel and the venv it is installed in."""

    wheel: Path
    bin: Path  # the venv's scripts folder
    cwd: Path  # outside the repository, holding a copy of an example
    env: dict[str, str]

    def run(self, *args: str, timeout: float = 300.0) -> subprocess.CompletedProcess[str]:
        """Run a program of the venv in ``cwd``; stdout and stderr captured."""
        return subprocess.run([str(self.bin / args[0]), *args[1:]], cwd=self.cwd, env=self.env,
                              capture_output=True, text=True, timeout=timeout)  # fmt: skip


def _copy_sources(dest: Path) -> None:
    """The files a clone has, and the built page (server/web/, reused when current: copies keep
    their modification times, which setup.py compares)."""
    dest.mkdir()
    for name in SOURCES:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=BUILD_LEFTOVERS)
        else:
            shutil.copy2(src, dest / name)
    (dest / "webui").mkdir()
    for name in WEBUI_SOURCES:
        src = ROOT / "webui" / name
        copy = shutil.copytree if src.is_dir() else shutil.copy2
        copy(src, dest / "webui" / name)
    if (ROOT / "webui" / "node_modules").is_dir():
        (dest / "webui" / "node_modules").symlink_to(ROOT / "webui" / "node_modules")


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    tmp = tmp_path_factory.mktemp("wheel")
    _copy_sources(tmp / "src")
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet",
                            str(tmp / "src"), "-w", str(tmp / "dist")],
                           capture_output=True, text=True, timeout=600)  # fmt: skip
    assert built.returncode == 0, built.stdout + built.stderr
    (wheel,) = (tmp / "dist").glob("taskstack-*.whl")
    base = getattr(sys, "_base_executable", None) or shutil.which("python3")
    venv = tmp / "venv"  # from the base interpreter: .venv's site-packages finds the repository
    subprocess.run([base, "-m", "venv", str(venv)], check=True, timeout=120)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.update(PATH=f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}", PYTHONUNBUFFERED="1")
    pip = subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet",
                          str(wheel)], env=env, capture_output=True, text=True,
                         timeout=INSTALL_TIMEOUT)  # fmt: skip
    assert pip.returncode == 0, pip.stdout + pip.stderr
    cwd = tmp / "work"
    cwd.mkdir()
    shutil.copy2(ROOT / "examples" / "two_variables.json", cwd / "two_variables.json")
    return Installed(wheel=wheel, bin=venv / "bin", cwd=cwd, env=env)


def test_the_wheel_holds_one_package_and_its_data(installed: Installed) -> None:
    """Only `taskstack` at top level, with the presets, robot models, page and docs assets."""
    names = zipfile.ZipFile(installed.wheel).namelist()
    assert {n.split("/")[0] for n in names} == {"taskstack", "taskstack-0.1.0.dist-info"}
    presets = {f"taskstack/presets/{p.name}" for p in (ROOT / "tasks" / "presets").glob("*.yaml")}
    models = {f"taskstack/robot/models/{p.name}" for p in (ROOT / "tasks/robot/models").glob("*")}
    web = "taskstack/server/web/"
    page = {web + "index.html", web + "vendor/swagger-ui/swagger-ui-bundle.js",
            web + "vendor/swagger-ui/swagger-ui.css", web + "vendor/swagger-ui/favicon-32x32.png",
            web + "vendor/redoc/redoc.standalone.js"}  # fmt: skip
    assert presets and models and (presets | models | page) <= set(names)
    assert any(re.fullmatch(web + r"assets/.+\.js", n) for n in names)


def test_only_the_taskstack_namespace_is_importable(installed: Installed) -> None:
    """`tasks`, `server`, `benchmarks` do not import; `taskstack` and its page are the venv's."""
    script = ("import importlib.util as u, json, taskstack.server.api.app as app; print(json.dumps("
              "[[n for n in ('tasks', 'server', 'benchmarks') if u.find_spec(n)],"
              " app.__file__, str(app.webui_dist())]))")  # fmt: skip
    r = installed.run("python", "-c", script)
    assert r.returncode == 0, r.stderr
    found, module, page = json.loads(r.stdout)
    venv = str(installed.bin.parent)
    assert found == [] and module.startswith(venv) and page.startswith(venv)


def test_every_cli_command_starts(installed: Installed) -> None:
    """`--help`, `solve` of an example and a short headless `run` exit 0 in the venv."""
    r = installed.run("taskstack", "--help")
    assert r.returncode == 0, r.stderr
    for command in ("solve", "run", "serve", "verify", "bench"):
        assert command in r.stdout
    r = installed.run("taskstack", "solve", "two_variables.json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["status"] == "optimal"
    r = installed.run("taskstack", "run", "dual_arm_assembly", "--headless", "--duration", "0.5")
    assert r.returncode == 0, r.stdout + r.stderr


def _read_until_ready(proc: subprocess.Popen[str]) -> str:
    """What ``serve`` printed up to its ``ready`` line (a reader thread: no blocking read)."""
    lines: Queue[str | None] = Queue()
    threading.Thread(target=lambda: [*map(lines.put, proc.stdout), lines.put(None)],
                     daemon=True).start()  # fmt: skip
    out: list[str] = []
    while True:
        try:
            line = lines.get(timeout=STARTUP_TIMEOUT)
        except Empty:
            break
        if line is None:
            break
        out.append(line)
        if line.startswith("ready"):
            return "".join(out)
    raise AssertionError("taskstack serve did not get ready:\n" + "".join(out))


def _assets(html: str) -> list[str]:
    """The URLs an HTML page loads (``src=`` and ``href=``; inline ``data:`` ones aside)."""
    return [u for u in re.findall(r'(?:src|href)="([^"]+)"', html) if not u.startswith("data:")]


def _fetch_page_and_assets(http: httpx.Client, path: str) -> list[str]:
    """GET ``path`` and each asset it references; all are local and answer 200 with a body."""
    r = http.get(path)
    assert r.status_code == 200, path
    assert not re.search(r"https?://", r.text), f"{path} references another host"
    assets = [urljoin(path, u) for u in _assets(r.text)]  # the page's are relative (./assets/)
    for url in assets:
        assert url.startswith("/"), (path, url)
        asset = http.get(url)
        assert asset.status_code == 200 and asset.content, (path, url)
    return assets


def test_serve_serves_the_page_docs_api_and_scene(installed: Installed) -> None:
    """`taskstack serve` answers `/`, a JS asset, `/docs`, `/redoc`, the API and the Viser port."""
    cmd = [str(installed.bin / "taskstack"), "serve", "--port", "0", "--viser-port", "0"]
    proc = subprocess.Popen(cmd, cwd=installed.cwd, env=installed.env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)  # fmt: skip
    try:
        text = _read_until_ready(proc)
        api = re.search(r"Taskstack API: (http://\S+)", text).group(1)
        viser = re.search(r"Viser scene:\s+(http://\S+)", text).group(1)
        with httpx.Client(base_url=api, timeout=30) as http:
            assets = _fetch_page_and_assets(http, "/")
            assert any(re.fullmatch(r"/assets/.+\.js", url) for url in assets), assets
            docs = _fetch_page_and_assets(http, "/docs")
            assert {"/vendor/swagger-ui/swagger-ui-bundle.js",
                    "/vendor/swagger-ui/swagger-ui.css"} <= set(docs)  # fmt: skip
            assert "/vendor/redoc/redoc.standalone.js" in _fetch_page_and_assets(http, "/redoc")
            for path in ("/docs", "/redoc"):  # the browser loads nothing from another host
                csp = http.get(path).headers["content-security-policy"]
                assert csp.startswith("default-src 'self'"), csp
            assert http.get("/openapi.json").json()["paths"]["/api/health"]
            health = http.get("/api/health").json()
            assert health["status"] == "ok" and health["viser_url"] == viser
            presets = http.get("/api/presets").json()
            assert "dual_arm_assembly" in json.dumps(presets)
        assert httpx.get(viser, timeout=30).status_code == 200
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(10)
