"""Tiny HTML builder on the stdlib: every value is escaped unless it is already `Markup`,
so names and log lines from a results folder can never inject markup into the report."""

from __future__ import annotations

import functools
import html as _html
import os
from collections.abc import Iterable
from pathlib import Path
from urllib.parse import quote

ASSETS = Path(__file__).resolve().parent / "assets"


class Markup(str):
    """A string that is already HTML."""


def render(content: object) -> Markup:
    """HTML for `content`: Markup as is, other scalars escaped, iterables joined."""
    if content is None:
        return Markup("")
    if isinstance(content, Markup):
        return content
    if isinstance(content, (str, int, float)):
        return Markup(_html.escape(str(content), quote=True))
    if isinstance(content, Iterable):
        return Markup("".join(render(c) for c in content))
    return Markup(_html.escape(str(content), quote=True))


def el(tag: str, *content: object, **attrs: object) -> Markup:
    """<tag attrs>content</tag>; attribute names: trailing '_' dropped, '_' becomes '-'."""
    parts = [tag]
    for key, value in attrs.items():
        if value is None or value is False:
            continue
        name = key.rstrip("_").replace("_", "-")
        if value is True:
            parts.append(name)
        else:
            parts.append(f'{name}="{_html.escape(str(value), quote=True)}"')
    open_tag = "<" + " ".join(parts) + ">"
    if tag in ("img", "br", "meta", "hr"):
        return Markup(open_tag)
    return Markup(f"{open_tag}{render(content)}</{tag}>")


def href(from_dir: Path, target: Path) -> str:
    """Relative URL from the folder of a page to a file, so the report opens from file://."""
    rel = os.path.relpath(Path(target), Path(from_dir))
    return "/".join(quote(part) for part in Path(rel).parts)


@functools.cache
def _stylesheet() -> str:
    """Read once per process: every run page inlines it."""
    return (ASSETS / "report.css").read_text(encoding="utf-8")


def page(title: str, body: object, subtitle: object = None) -> str:
    """A whole self-contained document: the stylesheet is inlined, nothing is fetched."""
    css = _stylesheet()
    return (
        "<!DOCTYPE html>\n"
        + el(
            "html",
            el(
                "head",
                Markup('<meta charset="utf-8">'),
                Markup('<meta name="viewport" content="width=device-width, initial-scale=1">'),
                el("title", title),
                el("style", Markup(css)),
            ),
            el(
                "body",
                el(
                    "header", el("h1", title), el("p", subtitle, class_="sub") if subtitle else None
                ),
                el("main", body),
            ),
            lang="en",
        )
        + "\n"
    )
