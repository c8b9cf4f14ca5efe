"""The OpenAPI schema of the REST API, without a running simulation.

``python -m taskstack.server.api.schema webui/openapi.json`` writes it;
 the web UI's TypeScript types
are generated from that file (``npm run gen:api``), and a test checks it is current.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any


def openapi_schema() -> dict[str, Any]:
    """The schema ``taskstack serve`` publishes at ``/openapi.json`` (test hooks excluded)."""
    from taskstack.server.api.app import create_app

    return create_app(live=None).openapi()  # type: ignore[arg-type]


def dump(schema: dict[str, Any]) -> str:
    return json.dumps(schema, indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    text = dump(openapi_schema())
    if args:
        Path(args[0]).write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
