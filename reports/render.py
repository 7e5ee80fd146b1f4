"""A small document model and its two renderings: self-contained HTML and Markdown.

The report's content is built once as a list of blocks (``reports.document``); this module
only turns blocks into text, so the HTML and the Markdown always say the same thing.
HTML embeds every figure as its SVG (a base64 ``data:image/svg+xml`` image: vector, so sharp
at any zoom, and isolated, so the ids of one figure's SVG cannot clash with another's), so
``report.html`` reads without a server and without the figures directory; Markdown links the
PNGs next to it.
"""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass
from pathlib import Path

from reports.figures import FigureFile


@dataclass(frozen=True)
class Heading:
    level: int
    text: str
    anchor: str = ""


@dataclass(frozen=True)
class Paragraph:
    text: str
    emphasis: str = ""  # "" or "warning"


@dataclass(frozen=True)
class Table:
    headers: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    caption: str = ""
    collapsed: bool = False  # wide detail tables start folded in HTML


@dataclass(frozen=True)
class FigureBlock:
    figure: FigureFile


@dataclass(frozen=True)
class Preformatted:
    text: str
    summary: str = ""  # collapsed under this summary line when given


@dataclass(frozen=True)
class BulletList:
    items: tuple[str, ...]


@dataclass(frozen=True)
class Notice:
    """A boxed warning: a title line and its bullets, inside one box (HTML ``<aside>``)."""

    title: str
    items: tuple[str, ...]


@dataclass(frozen=True)
class Link:
    """A link to a file next to the document (``href`` relative to it) or to an anchor."""

    text: str
    href: str
    note: str = ""  # plain text after the link


@dataclass(frozen=True)
class LinkList:
    items: tuple[Link, ...]


Block = Heading | Paragraph | Table | FigureBlock | Preformatted | BulletList | Notice | LinkList

CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; max-width: 1150px;
       margin: 1.5em auto; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { border-bottom: 2px solid #444; padding-bottom: .2em; }
h2 { border-bottom: 1px solid #bbb; margin-top: 2em; }
table { border-collapse: collapse; margin: .8em 0; font-size: 0.88em; }
th, td { border: 1px solid #ccc; padding: .25em .55em; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
tr:nth-child(even) td { background: #fafafa; }
caption { caption-side: top; text-align: left; font-style: italic; padding-bottom: .3em; }
figure { margin: 1.2em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: .88em; color: #444; }
pre { background: #f6f6f6; padding: .7em; overflow-x: auto; font-size: .82em; }
.warning { background: #fff4e0; border-left: 4px solid #e0a020; padding: .4em .8em; }
aside.warning { margin: 1em 0; }
aside.warning > p { margin: .2em 0; font-weight: bold; }
aside.warning > ul { margin: .3em 0; padding-left: 1.4em; }
.verdict-agrees { color: #17692a; font-weight: bold; }
.verdict-disagrees { color: #a01818; font-weight: bold; }
nav ul { display: flex; flex-wrap: wrap; gap: .2em 1.2em; list-style: none; padding: 0;
         font-size: .85em; }
.wide { overflow-x: auto; }
details > summary { cursor: pointer; color: #245; margin: .6em 0; }
"""


def _cell_html(text: str) -> str:
    escaped = html.escape(text)
    if text in ("agrees", "disagrees"):
        return f'<span class="verdict-{text}">{escaped}</span>'
    return escaped


def figure_data_uri(figure: FigureFile) -> str:
    """The figure's SVG as a data URI (PNG when the SVG file is missing)."""
    if figure.svg.is_file():
        data = base64.b64encode(figure.svg.read_bytes()).decode("ascii")
        return f"data:image/svg+xml;base64,{data}"
    return "data:image/png;base64," + base64.b64encode(figure.png.read_bytes()).decode("ascii")


def _link_html(link: Link) -> str:
    note = f" {html.escape(link.note)}" if link.note else ""
    return f'<a href="{html.escape(link.href)}">{html.escape(link.text)}</a>{note}'


def to_html(title: str, blocks: list[Block]) -> str:
    """The whole report as one self-contained HTML page (figures inlined as SVG)."""
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title>",
        f"<style>{CSS}</style></head><body>",
    ]
    contents = [b for b in blocks if isinstance(b, Heading) and b.level == 2 and b.anchor]
    for block in blocks:
        if isinstance(block, Heading):
            anchor = f' id="{html.escape(block.anchor)}"' if block.anchor else ""
            parts.append(f"<h{block.level}{anchor}>{html.escape(block.text)}</h{block.level}>")
            if block.level == 1 and contents:
                items = "".join(
                    f'<li><a href="#{html.escape(h.anchor)}">{html.escape(h.text)}</a></li>'
                    for h in contents
                )
                parts.append(f"<nav><ul>{items}</ul></nav>")
        elif isinstance(block, Paragraph):
            css = f' class="{block.emphasis}"' if block.emphasis else ""
            parts.append(f"<p{css}>{html.escape(block.text)}</p>")
        elif isinstance(block, BulletList):
            items = "".join(f"<li>{html.escape(item)}</li>" for item in block.items)
            parts.append(f"<ul>{items}</ul>")
        elif isinstance(block, Table):
            caption = f"<caption>{html.escape(block.caption)}</caption>" if block.caption else ""
            head = "".join(f"<th>{html.escape(h)}</th>" for h in block.headers)
            body = "".join(
                "<tr>" + "".join(f"<td>{_cell_html(c)}</td>" for c in row) + "</tr>"
                for row in block.rows
            )
            table = (
                f'<div class="wide"><table>{caption}<thead><tr>{head}</tr></thead>'
                f"<tbody>{body}</tbody></table></div>"
            )
            if block.collapsed:
                label = f"full table: {len(block.rows)} rows x {len(block.headers)} columns"
                table = f"<details><summary>{label}</summary>{table}</details>"
            parts.append(table)
        elif isinstance(block, Notice):
            items = "".join(f"<li>{html.escape(item)}</li>" for item in block.items)
            parts.append(
                f'<aside class="warning" role="note"><p>{html.escape(block.title)}</p>'
                f"<ul>{items}</ul></aside>"
            )
        elif isinstance(block, LinkList):
            items = "".join(f"<li>{_link_html(link)}</li>" for link in block.items)
            parts.append(f"<ul>{items}</ul>")
        elif isinstance(block, FigureBlock):
            figure = block.figure
            parts.append(
                f'<figure id="fig-{html.escape(figure.name)}">'
                f'<img src="{figure_data_uri(figure)}" alt="{html.escape(figure.alt_text)}">'
                f"<figcaption><b>{html.escape(figure.title)}.</b> {html.escape(figure.caption)} "
                f"(files: figures/{html.escape(figure.png.name)}, "
                f"figures/{html.escape(figure.svg.name)})</figcaption></figure>"
            )
        elif isinstance(block, Preformatted):
            pre = f"<pre>{html.escape(block.text)}</pre>"
            if block.summary:
                pre = f"<details><summary>{html.escape(block.summary)}</summary>{pre}</details>"
            parts.append(pre)
    parts.append("</body></html>")
    return "\n".join(parts)


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _md_alt(text: str) -> str:
    """Image alt text that cannot close the ``![...]`` early."""
    return " ".join(text.replace("[", "\\[").replace("]", "\\]").split())


def to_markdown(title: str, blocks: list[Block], figures_relative: str = "figures") -> str:
    """The whole report as Markdown; figures link to ``figures_relative``/<name>.png."""
    lines: list[str] = []
    for block in blocks:
        if isinstance(block, Heading):
            lines += [f"{'#' * block.level} {block.text}", ""]
        elif isinstance(block, Paragraph):
            prefix = "> **Note:** " if block.emphasis == "warning" else ""
            lines += [prefix + block.text, ""]
        elif isinstance(block, BulletList):
            lines += [f"- {item}" for item in block.items] + [""]
        elif isinstance(block, Notice):
            lines += [f"> **{block.title}**", ">", *(f"> - {item}" for item in block.items), ""]
        elif isinstance(block, LinkList):
            lines += [
                f"- [{_md_cell(link.text)}]({link.href})" + (f" {link.note}" if link.note else "")
                for link in block.items
            ] + [""]
        elif isinstance(block, Table):
            if block.caption:
                lines += [f"*{block.caption}*", ""]
            lines.append("| " + " | ".join(_md_cell(h) for h in block.headers) + " |")
            lines.append("|" + "---|" * len(block.headers))
            lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in block.rows]
            lines.append("")
        elif isinstance(block, FigureBlock):
            figure = block.figure
            path = Path(figures_relative) / figure.png.name
            lines += [
                f"![{_md_alt(figure.alt_text)}]({path.as_posix()})",
                "",
                f"*{figure.title}.* {figure.caption} (SVG: {figures_relative}/{figure.svg.name})",
                "",
            ]
        elif isinstance(block, Preformatted):
            if block.summary:
                lines += [f"<details><summary>{html.escape(block.summary)}</summary>", ""]
            lines += ["```", block.text.rstrip("\n"), "```", ""]
            if block.summary:
                lines += ["</details>", ""]
    if not lines or not lines[0].startswith("# "):
        lines = [f"# {title}", "", *lines]
    return "\n".join(lines)
