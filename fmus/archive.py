"""The parts every FMU archive shares: reproducible zip bytes and documentation/index.html."""
from __future__ import annotations

import html
import io
import zipfile
from pathlib import Path

_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def documentation(m) -> bytes:
    """documentation/index.html: the interface table and the model's README (m: compile.Model)."""
    itf, model_identifier = m.interface, m.identifier
    readme = m.folder / "README.md"
    text = readme.read_text() if readme.exists() else ""
    rows = "\n".join(
        f"<tr><td><code>{html.escape(n)}</code></td><td>{v.causality}</td><td>{v.type}</td>"
        f"<td>{html.escape(v.unit)}</td><td>{html.escape(str(v.flat_start()[k]) if v.causality != 'output' else '')}</td>"
        f"<td>{html.escape(v.description)}</td></tr>"
        for n, v, k in itf.scalars)
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{model_identifier}</title>"
            "<style>body{font-family:sans-serif;max-width:70em;margin:auto}td,th{border:1px solid #ccc;"
            "padding:2px 6px}table{border-collapse:collapse}pre{white-space:pre-wrap}</style></head><body>"
            f"<h1>{model_identifier}</h1><p>{html.escape(itf.description)}</p>"
            "<h2>Interface</h2><table><tr><th>name</th><th>causality</th><th>type</th><th>unit</th>"
            f"<th>start</th><th>description</th></tr>{rows}</table>"
            f"<h2>Model documentation</h2><pre>{html.escape(text)}</pre></body></html>").encode()


def write_zip(target: Path, entries: dict[str, bytes]) -> Path:
    """The archive with sorted entries, a fixed date and fixed permissions, written atomically."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, _ZIP_DATE)
            info.external_attr = (0o755 if name.startswith("binaries/") else 0o644) << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, entries[name])
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(target.name + ".tmp")
    tmp.write_bytes(buf.getvalue())
    tmp.replace(target)
    return target
