"""``/docs`` and ``/redoc``: Swagger UI and ReDoc from the built page's vendor/ folder."""

from __future__ import annotations

import re
from pathlib import Path

from fastapi.testclient import TestClient
from taskstack.server.api import create_app
from taskstack.server.api.app import PACKAGE_WEB_DIR, webui_dist
from taskstack.server.live import LiveClient

VENDOR_FILES = ("swagger-ui/swagger-ui-bundle.js", "swagger-ui/swagger-ui.css",
                "swagger-ui/favicon-32x32.png", "redoc/redoc.standalone.js")  # fmt: skip


def _built_page(root: Path) -> Path:
    """A stand-in for server/web/: an index.html and the docs' assets."""
    (root / "index.html").write_text("<html>webui</html>")
    for name in VENDOR_FILES:
        (root / "vendor" / name).parent.mkdir(parents=True, exist_ok=True)
        (root / "vendor" / name).write_text(f"/* {name} */")
    return root


def test_docs_pages_load_only_local_assets(live: LiveClient, tmp_path: Path) -> None:
    """Both pages reference the vendor/ files, no other host, and forbid other hosts (CSP)."""
    with TestClient(create_app(live=live, static_dir=_built_page(tmp_path))) as c:
        for path in ("/docs", "/redoc"):
            r = c.get(path)
            assert r.status_code == 200
            assert not re.search(r"https?://", r.text), path
            assert r.headers["content-security-policy"].startswith("default-src 'self'")
            for url in re.findall(r'(?:src|href)="([^"]+)"', r.text):
                assert c.get(url).status_code == 200, (path, url)
        assert "/vendor/swagger-ui/swagger-ui-bundle.js" in c.get("/docs").text
        assert "/vendor/redoc/redoc.standalone.js" in c.get("/redoc").text


def test_docs_without_a_built_page_say_how_to_build_it(live: LiveClient, tmp_path: Path) -> None:
    """A page without vendor/ gives a short note linking the schema, not a blank page."""
    (tmp_path / "index.html").write_text("<html>webui</html>")
    with TestClient(create_app(live=live, static_dir=tmp_path)) as c:
        r = c.get("/docs")
        assert r.status_code == 200 and "make webui" in r.text and "/openapi.json" in r.text
        assert c.get("/openapi.json").status_code == 200


def test_the_page_is_found_in_the_package(monkeypatch, tmp_path: Path) -> None:
    """The built page is the package's web/ folder; ``$TASKSTACK_WEBUI_DIST`` overrides it."""
    import taskstack.server

    monkeypatch.delenv("TASKSTACK_WEBUI_DIST", raising=False)
    assert Path(taskstack.server.__file__).resolve().parent / "web" == PACKAGE_WEB_DIR
    built = (PACKAGE_WEB_DIR / "index.html").is_file()
    assert webui_dist() == (PACKAGE_WEB_DIR if built else None)
    monkeypatch.setenv("TASKSTACK_WEBUI_DIST", str(_built_page(tmp_path)))
    assert webui_dist() == tmp_path
