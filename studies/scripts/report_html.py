"""The HTML page of `powderbed report` (report.py): one self-contained file, the figures beside it
by relative links, no scripts or style sheets from elsewhere (it opens from a copied folder)."""
import html
import os

STYLE = """body { font-family: sans-serif; max-width: 1300px; margin: 1em auto; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.6em; text-align: left; }
th { background: #eee; } img { max-width: 100%; border: 1px solid #ddd; }
figure { margin: 1em 0 2em; } figcaption { font-size: 0.9em; color: #444; }
.source { color: #666; font-size: 0.85em; }"""


def table(title, header, rows):
    e = html.escape
    out = [f"<h3>{e(title)}</h3>", "<table>"]
    if any(header):
        out.append("<tr>" + "".join(f"<th>{e(str(h))}</th>" for h in header) + "</tr>")
    out += ["<tr>" + "".join(f"<td>{e(str(c))}</td>" for c in row) + "</tr>" for row in rows]
    out.append("</table>")
    return "\n".join(out)


def figure(png, caption):
    e = html.escape
    return (f'<figure><a href="{e(png)}"><img src="{e(png)}" alt="{e(png)}"></a>'
            f"<figcaption>{e(caption)}</figcaption></figure>")


def page(title, sections, notes=()):
    """sections: [{title, source, figures: [(png, caption)], tables: [(title, header, rows)], notes}]."""
    e = html.escape
    body = [f"<h1>{e(title)}</h1>"] + [f"<p>{e(n)}</p>" for n in notes]
    body.append("<ul>" + "".join(f'<li><a href="#s{k}">{e(s["title"])}</a></li>' for k, s in enumerate(sections))
                + "</ul>")
    for k, s in enumerate(sections):
        body.append(f'<h2 id="s{k}">{e(s["title"])}</h2>')
        body.append(f'<p class="source">from {e(s["source"])}</p>')
        body += [f"<p>{e(n)}</p>" for n in s.get("notes", [])]
        body += [figure(png, caption) for png, caption in s["figures"]]
        body += [table(*t) for t in s["tables"]]
    return ("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\">"
            f"<title>{e(title)}</title><style>{STYLE}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")


def write_atomic(path, text):
    """path.tmp, then a rename: a reader never sees half a page."""
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
    os.replace(tmp, path)
