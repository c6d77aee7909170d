"""A self-contained HTML report: figures embedded as PNG data URIs, tables, settings, versions, timings.

Pure text generation over plain data (no numerical work, no plotting): a
:class:`Report` collects sections of tables, figures and notes, and
:meth:`Report.html` renders them.  Nothing is fetched from the network when
the file is opened.
"""

from __future__ import annotations

import base64
import html
import io
from dataclasses import dataclass, field

__all__ = ["Table", "Figure", "Section", "Report", "figure_png"]


def figure_png(fig, dpi=100):
    """PNG bytes of a matplotlib figure (the figure is closed).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    dpi : int

    Returns
    -------
    bytes
    """
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return buf.getvalue()


@dataclass(frozen=True)
class Table:
    """A table: header row and body rows of already formatted cells.

    Parameters
    ----------
    header : tuple of str
    rows : tuple of tuple of str
    caption : str
    """

    header: tuple
    rows: tuple
    caption: str = ""

    def html(self):
        """The table as HTML."""
        head = "".join(f"<th>{html.escape(str(h))}</th>" for h in self.header)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in self.rows)
        cap = f"<caption>{html.escape(self.caption)}</caption>" if self.caption else ""
        return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


@dataclass(frozen=True)
class Figure:
    """An embedded PNG figure with a caption.

    Parameters
    ----------
    png : bytes
    caption : str
    """

    png: bytes
    caption: str

    def html(self):
        """The figure as HTML with a data URI."""
        data = base64.b64encode(self.png).decode("ascii")
        cap = html.escape(self.caption)
        return f'<figure><img alt="{cap}" src="data:image/png;base64,{data}"><figcaption>{cap}</figcaption></figure>'


@dataclass(frozen=True)
class Section:
    """One study of the report.

    Parameters
    ----------
    title : str
    items : tuple
        :class:`Table`, :class:`Figure` or str (a paragraph of plain text).
    seconds : float
        Wall time of the study [s].
    """

    title: str
    items: tuple
    seconds: float = 0.0

    def html(self):
        """The section as HTML."""
        parts = [f"<h2>{html.escape(self.title)} <small>({self.seconds:.1f} s)</small></h2>"]
        for item in self.items:
            parts.append(item.html() if hasattr(item, "html") else f"<p>{html.escape(str(item))}</p>")
        return "<section>" + "".join(parts) + "</section>"


_CSS = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
h2 small{color:#777;font-weight:normal;font-size:.7em}
table{border-collapse:collapse;margin:1em 0;font-size:.9em}caption{text-align:left;font-weight:bold;padding:.3em 0}
th,td{border:1px solid #bbb;padding:.25em .6em;text-align:right}th{background:#eee}
td:first-child,th:first-child{text-align:left}
figure{margin:1em 0}img{max-width:100%;border:1px solid #ddd}figcaption{font-size:.85em;color:#555}
pre{background:#f6f6f6;padding:.6em;overflow:auto;font-size:.8em;max-height:30em}
"""


@dataclass
class Report:
    """Sections plus the run's metadata.

    Parameters
    ----------
    title : str
    sections : list of Section
    settings : dict of str to str
        Label -> scenario TOML text (shown verbatim).
    versions : dict of str to str
        Software and machine.
    notes : list of str
        Paragraphs shown under the title.
    """

    title: str
    sections: list = field(default_factory=list)
    settings: dict = field(default_factory=dict)
    versions: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    def html(self):
        """The whole report as one HTML document (UTF-8)."""
        total = sum(s.seconds for s in self.sections)
        timing = Table(("study", "wall time [s]"), tuple((s.title, f"{s.seconds:.1f}") for s in self.sections) + (("total", f"{total:.1f}"),))
        versions = Table(("component", "version"), tuple(self.versions.items()))
        settings = "".join(
            f"<details><summary>{html.escape(k)}</summary><pre>{html.escape(v)}</pre></details>" for k, v in self.settings.items()
        )
        notes = "".join(f"<p>{html.escape(n)}</p>" for n in self.notes)
        body = "".join(s.html() for s in self.sections)
        return (
            "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            f"<title>{html.escape(self.title)}</title><style>{_CSS}</style></head><body>"
            f"<h1>{html.escape(self.title)}</h1>{notes}{body}"
            f"<section><h2>Run</h2>{timing.html()}{versions.html()}<h3>Settings</h3>{settings}</section>"
            "</body></html>"
        )
