"""Text a scene supplies (its name, description, paths) made safe for each place it is shown."""

from __future__ import annotations

import html
import re

_MARKDOWN_SPECIAL = re.compile(r"([\\`*\[\]|]|(?<![A-Za-z0-9])_|_(?![A-Za-z0-9]))")


def html_text(text: object) -> str:
    """Escaped for HTML text and attribute values."""
    return html.escape(str(text), quote=True)


def markdown_text(text: object) -> str:
    """Escaped for Markdown running text or a table cell: every character Markdown (or the HTML it
    passes through) would act on is backslash-escaped, line breaks become spaces; an underscore
    inside a word, which starts no emphasis, is left as it is."""
    text = html.escape(" ".join(str(text).split()), quote=False)  # < > & as entities, which Markdown keeps
    text = _MARKDOWN_SPECIAL.sub(r"\\\1", text)
    text = re.sub(r"^([#+\-=!])", r"\\\1", text)  # a block marker at the start
    return re.sub(r"^(\d+)([.)])", r"\1\\\2", text)  # an ordered-list marker at the start


def markdown_code(text: object) -> str:
    """A Markdown code span holding ``text`` literally (a path): fenced by more backticks than any
    run inside it; Markdown escapes the HTML in a code span."""
    one_line = " ".join(str(text).split())
    fence = "`" * (max((len(m) for m in re.findall(r"`+", one_line)), default=0) + 1)
    return f"{fence} {one_line} {fence}" if one_line.startswith("`") or one_line.endswith("`") else \
        f"{fence}{one_line}{fence}"


def plot_text(text: object) -> str:
    """For a matplotlib title or label: '$' would start mathtext (and a bad formula raises)."""
    return " ".join(str(text).split()).replace("$", r"\$")
