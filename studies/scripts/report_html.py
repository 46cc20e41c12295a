"""The HTML page of `powderbed report` (report.py): one self-contained file, the figures beside it
by relative links, no scripts or style sheets from elsewhere (it opens from a copied folder)."""
import html
import os

STYLE = """body { font-family: sans-serif; max-width: 1300px; margin: 1em auto; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.6em; text-align: left; }
th { background: #eee; } img { max-width: 100%; border: 1px solid #ddd; }
figure { margin: 1em 0 2em; } figcaption { font-size: 0.9em; color: #444; }
.source { color: #666; font-size: 0.85em; }
.verdict { border: 1px solid #bbb; background: #f7f7f7; padding: 0.3em 1em; margin: 0.5em 0 1em; }
.verdict.ok { border-color: #7b7; background: #f1f9f1; }
.warning { border: 2px solid #d80; background: #fff3dc; padding: 0.3em 1em; margin: 0.5em 0 1em; }
pre { background: #f7f7f7; border: 1px solid #ddd; padding: 0.5em; font-size: 0.85em; overflow-x: auto; }
details { margin: 0.3em 0; } summary { cursor: pointer; }
.verdict ul, .warning ul { margin: 0.3em 0; padding-left: 1.3em; } .verdict li, .warning li { margin: 0.2em 0; }"""


class Link:
    """A table cell (or part of one) that links to a file beside the page."""

    def __init__(self, text, href):
        self.text, self.href = text, href


def cell(c):
    """A table cell's HTML: text escaped, a Link as a link, a list or tuple as its parts in a row."""
    e = html.escape
    if isinstance(c, Link):
        return f'<a href="{e(c.href)}">{e(c.text)}</a>'
    if isinstance(c, (list, tuple)):
        return "".join(cell(x) for x in c)
    return e(str(c))


def table(title, header, rows):
    e = html.escape
    out = [f"<h3>{e(title)}</h3>", "<table>"]
    if any(header):
        out.append("<tr>" + "".join(f"<th>{e(str(h))}</th>" for h in header) + "</tr>")
    out += ["<tr>" + "".join(f"<td>{cell(c)}</td>" for c in row) + "</tr>" for row in rows]
    out.append("</table>")
    return "\n".join(out)


def figure(png, caption):
    e = html.escape
    return (f'<figure><a href="{e(png)}"><img src="{e(png)}" alt="{e(png)}"></a>'
            f"<figcaption>{e(caption)}</figcaption></figure>")


def verdict(lines, warnings):
    """The box at the top of a section: its verdict lines, then its warnings in a warning box (or
    "no warnings" in the verdict box, styled as fine)."""
    e = html.escape
    items = "".join(f"<li>{e(str(n))}</li>" for n in lines)
    if not warnings:
        return f'<div class="verdict ok"><ul>{items}<li>No warnings.</li></ul></div>'
    box = "".join(f"<li>{e(str(n))}</li>" for n in warnings)
    return ((f'<div class="verdict"><ul>{items}</ul></div>\n' if items else "") +
            f'<div class="warning"><strong>Warning{"s" if len(warnings) > 1 else ""} ({len(warnings)})</strong>'
            f"<ul>{box}</ul></div>")


def page(title, sections, notes=()):
    """sections: [{title, source, figures: [(png, caption)], tables: [(title, header, rows)], notes,
    verdict: [lines], warnings: [lines]}]; verdict and warnings (optional) come first, in boxes.
    notes: lines under the title (text, or Links and text in a list)."""
    e = html.escape
    body = [f"<h1>{e(title)}</h1>"] + [f'<p class="source">{cell(n)}</p>' for n in notes]
    body.append("<ul>" + "".join(f'<li><a href="#s{k}">{e(s["title"])}</a></li>' for k, s in enumerate(sections))
                + "</ul>")
    for k, s in enumerate(sections):
        body.append(f'<h2 id="s{k}">{e(s["title"])}</h2>')
        if s.get("source"):
            body.append(f'<p class="source">from {e(s["source"])}</p>')
        if s.get("verdict") or s.get("warnings"):
            body.append(verdict(s.get("verdict", []), s.get("warnings", [])))
        body += [f"<p>{cell(n)}</p>" for n in s.get("notes", [])]
        body += [figure(png, caption) for png, caption in s["figures"]]
        body += [table(*t) for t in s["tables"]]
        body += [f"<details><summary>{e(title)}</summary><pre>{e(text)}</pre></details>"
                 for title, text in s.get("details", [])]
    return ("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\">"
            f"<title>{e(title)}</title><style>{STYLE}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")


def write_atomic(path, text):
    """path.tmp, then a rename: a reader never sees half a page."""
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
    os.replace(tmp, path)
