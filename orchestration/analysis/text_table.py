"""Plain-text tables for the command line: columns padded to their widest cell (the last
column is not padded), a dashed rule under the header, and optional note lines under a row."""
from __future__ import annotations


def table_lines(header, rows, notes: dict[int, list[str]] | None = None) -> list[str]:
    """The lines of the table; `notes` maps a row's index to lines printed under it."""
    rows = [tuple(str(c) for c in r) for r in rows]
    widths = [max(len(h), *(len(r[k]) for r in rows)) if rows else len(h) for k, h in enumerate(header)]
    widths[-1] = 0
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths)).rstrip(),
             "  ".join("-" * max(w, len(h)) for h, w in zip(header, widths))]
    for k, r in enumerate(rows):
        lines.append("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
        lines += (notes or {}).get(k, [])
    return lines
