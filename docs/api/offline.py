"""MkDocs hook: the 404 page's links relative to the site's root, where 404.html lies, so that it works
opened from disk. MkDocs makes an error page's links absolute (``/…``, or ``site_url``'s path) so that a
server can show it at any depth; this site has no ``site_url`` and is read from disk as often as served.
"""

from __future__ import annotations

from typing import Any


def on_template_context(context: dict[str, Any], template_name: str, **kwargs: Any) -> dict[str, Any]:
    if template_name == "404.html":
        context["base_url"] = "."
    return context
