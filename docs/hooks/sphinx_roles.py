"""MkDocs hook: the docstrings' Sphinx roles (``:class:`X```) shown as code, not as role text.

The docstrings are written for both ``help()`` and the reference; mkdocstrings renders their
Markdown, where a role arrives as ``:class:<code>X</code>``. The role prefix (and Sphinx's ``~``
short-name marker) is dropped; ``.. code-block::`` directives become plain code blocks.
"""

from __future__ import annotations

import re

_ROLE = re.compile(r":(?:class|mod|func|meth|attr|data|obj|exc|math|ref):<code>~?([^<]*)</code>")
_SHORT = re.compile(r"<code>~([\w.]+)\.(\w+)</code>")
_DIRECTIVE = re.compile(r"<p>\.\. code-block:: \w+</p>")


def on_page_content(html: str, **_: object) -> str:
    """Rewrite the role markup of one rendered page."""
    html = _ROLE.sub(r"<code>\1</code>", html)
    html = _SHORT.sub(r"<code>\2</code>", html)
    return _DIRECTIVE.sub("", html)
