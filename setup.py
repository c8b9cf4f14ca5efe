"""Packages of the one `taskstack` namespace, mapped from the design card's folders.

Building the wheel also builds the web UI (webui/ → server/web/, package data of
`taskstack.server`) when the built page is missing or older than its sources, so the wheel
serves the page and the API docs with no repository around. An editable install skips it:
`make webui` builds into the same folder, where the package finds it.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from setuptools import find_packages, setup
from setuptools.command.build_py import build_py
from setuptools.command.sdist import sdist

ROOT = Path(__file__).resolve().parent
WEBUI = ROOT / "webui"
BUILT_PAGE = ROOT / "server" / "web"  # vite.config.ts: build.outDir
# What the built page is made of: newer than index.html → rebuild.
PAGE_SOURCES = ("src", "index.html", "package.json", "package-lock.json", "vite.config.ts")

# import name → folder: the library, the application, the benchmarks.
PACKAGE_DIRS = {
    "taskstack": "tasks",
    "taskstack.server": "server",
    "taskstack.benchmarks": "benchmarks",
}


def _packages() -> list[str]:
    found = []
    for name, folder in PACKAGE_DIRS.items():
        found += [name] + [f"{name}.{sub}" for sub in find_packages(folder)]
    return found


def _newest_mtime(paths: list[Path]) -> float:
    """The latest modification time [s] of ``paths`` and the files under them."""
    newest = 0.0
    for path in paths:
        files = path.rglob("*") if path.is_dir() else [path]
        newest = max([newest, *(f.stat().st_mtime for f in files if f.is_file())])
    return newest


def page_is_stale() -> bool:
    """True when server/web/ has no index.html or is older than a file of webui/."""
    index = BUILT_PAGE / "index.html"
    if not index.is_file():
        return True
    sources = [WEBUI / name for name in PAGE_SOURCES if (WEBUI / name).exists()]
    return _newest_mtime(sources) > index.stat().st_mtime


def build_page() -> None:
    """``npm ci`` (when webui/node_modules is missing) and ``npm run build`` in webui/.

    Raises:
        SystemExit: npm is not installed and there is no built page to ship.
    """
    npm = shutil.which("npm")
    if npm is None:
        if (BUILT_PAGE / "index.html").is_file():
            print("warning: no npm: packaging server/web/ as built (older than webui/)")
            return
        raise SystemExit(
            "error: building the taskstack wheel needs the web UI: install Node.js with npm "
            "(https://nodejs.org) or build it first (`make webui`, or `npm ci && npm run build` "
            "in webui/), which writes server/web/"
        )
    if not (WEBUI / "node_modules").is_dir():
        subprocess.run([npm, "ci", "--no-audit", "--no-fund"], cwd=WEBUI, check=True)
    subprocess.run([npm, "run", "build"], cwd=WEBUI, check=True)


def ensure_page() -> None:
    """Build the page when it is stale; without webui/ (an sdist) it must already be built."""
    if (WEBUI / "package.json").is_file():
        if page_is_stale():
            build_page()
    elif not (BUILT_PAGE / "index.html").is_file():
        raise SystemExit("error: no built web UI (server/web/index.html) to package")


class BuildPyWithPage(build_py):
    """``build_py`` that builds the web UI first, so it is copied as package data."""

    def run(self) -> None:
        if not self.editable_mode:  # editable: the package finds server/web/ in place
            ensure_page()
        super().run()


class SdistWithPage(sdist):
    """``sdist`` that ships the built page (it has no webui/, the wheel is built from it)."""

    def run(self) -> None:
        ensure_page()
        super().run()


setup(
    packages=_packages(),
    package_dir=PACKAGE_DIRS,
    # Data files: only pyproject's package-data globs (server/web/ is no Python package).
    include_package_data=False,
    cmdclass={"build_py": BuildPyWithPage, "sdist": SdistWithPage},
)
