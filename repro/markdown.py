"""A small Markdown renderer for the report's own Markdown: headings, tables, lists, code, emphasis.

Only what ``repro.report`` writes is supported (no raw HTML, no nested lists); everything else is
escaped, so a claim's text can never inject markup into the page.
"""

from __future__ import annotations

import html
import re

__all__ = ["md_to_html"]


def _inline(s: str) -> str:
    s = html.escape(s, quote=False)
    s = re.sub(r"``([^`]+)``", r"<code>\1</code>", s)  # reStructuredText literals (the verdict rule)
    s = re.sub(r"`([^`]+)`", r"<code>\1</code>", s)
    s = re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", s)
    s = re.sub(r"(?<![\w*])\*([^*\s][^*]*?)\*(?![\w*])", r"<i>\1</i>", s)
    s = re.sub(r"(?<![\w])_\(([^)]*)\)_", r"<i>(\1)</i>", s)
    s = re.sub(
        r"\[([^\]]+)\]\(([^)\s]+)\)",
        lambda m: (
            f"<a href='{m.group(2)}'>{m.group(1)}</a>"
            if not m.group(2).startswith(("http:", "https:"))
            else f"{m.group(1)} ({m.group(2)})"
        ),
        s,
    )
    return s


def _cells(line: str) -> list[str]:
    body = line.strip()
    body = body[1:] if body.startswith("|") else body
    body = body[:-1] if body.endswith("|") and not body.endswith("\\|") else body
    return [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", body)]


def md_to_html(text: str, shift: int = 0, top: int = 1) -> str:
    """Render the subset of Markdown the report writes: ATX headings (shifted by ``shift`` levels, none
    above ``top``), pipe tables, bullet lists with indented continuation lines, fenced and indented code,
    inline code, bold, italics and relative links (an http(s) link is printed, never fetched)."""
    out: list[str] = []
    lines = text.split("\n")
    i, para, in_list = 0, [], False

    def close_para() -> None:
        nonlocal para
        if para:
            out.append("<p>" + "<br>".join(_inline(p) for p in para) + "</p>")
            para = []

    def close_list() -> None:
        nonlocal in_list
        if in_list:
            out.append("</ul>")
            in_list = False

    while i < len(lines):
        ln = lines[i]
        st = ln.strip()
        if st.startswith("```"):
            close_para()
            close_list()
            j = i + 1
            while j < len(lines) and not lines[j].strip().startswith("```"):
                j += 1
            out.append("<pre>" + html.escape("\n".join(lines[i + 1 : j])) + "</pre>")
            i = j + 1
            continue
        if in_list and st and ln[:1] in (" ", "\t") and out[-1].endswith("</li>"):
            out[-1] = out[-1][: -len("</li>")] + " " + _inline(st) + "</li>"  # a bullet's continuation line
            i += 1
            continue
        if ln.startswith("    ") and st and not para and not in_list:
            j = i
            while j < len(lines) and (lines[j].startswith("    ") or not lines[j].strip()):
                j += 1
            block = [b[4:] for b in lines[i:j]]
            while block and not block[-1].strip():
                block.pop()
            out.append("<pre>" + html.escape("\n".join(block)) + "</pre>")
            i = j
            continue
        m = re.match(r"^(#{1,6})\s+(.*)$", st)
        if m:
            close_para()
            close_list()
            n = min(6, max(top, len(m.group(1)) + shift))
            out.append(f"<h{n}>{_inline(m.group(2))}</h{n}>")
        elif st.startswith("|"):
            close_para()
            close_list()
            block = []
            while i < len(lines) and lines[i].strip().startswith("|"):
                block.append(lines[i])
                i += 1
            rows = [
                _cells(b) for b in block if not re.match(r"^\|?\s*:?-{2,}", b.strip().lstrip("|").strip())
            ]
            if rows:
                head = "".join(f"<th>{_inline(c)}</th>" for c in rows[0])
                body = "".join(
                    "<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in rows[1:]
                )
                out.append(
                    f"<div class='scroll'><table><thead><tr>{head}</tr></thead><tbody>{body}</tbody>"
                    "</table></div>"
                )
            continue
        elif re.match(r"^[-*]\s+", st):
            close_para()
            if not in_list:
                out.append("<ul>")
                in_list = True
            item = re.sub(r"^[-*]\s+", "", st)
            out.append(f"<li>{_inline(item)}</li>")
        elif not st:
            close_para()
            close_list()
        else:
            close_list()
            para.append(st)
        i += 1
    close_para()
    close_list()
    return "\n".join(out)
