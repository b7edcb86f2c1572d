"""Build the FMUs reproducibly: `python -m fmus.build [--out build/fmus] [names...]`.

Each FMU packs its own model core and the shared numerical code (`fmus/common`) into
`resources/` under a package name unique to the FMU and to its sources' hash, so that
several of our FMUs, or two builds of one of them, share no module in one Python process.
The same sources give the same bytes: the GUID comes from the sources' hash, the zip
entries are sorted and carry a fixed date, and no build time is written.
"""
from __future__ import annotations

import argparse
import hashlib
import html
import io
import shutil
import sys
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree.ElementTree import tostring

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
DEFAULT_OUT = ROOT / "build" / "fmus"

# FMU model identifier -> (source folder under fmus/, slave class module inside it)
FMUS = {
    "Plant": "plant",
    "Sensors": "sensors",
    "AdcsFsw": "adcs_fsw",
}
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)
_SKIP = {"__pycache__", "tests", "reference"}


def _sources(folder: str) -> list[Path]:
    files = []
    for base in (HERE / "common", HERE / folder):
        files += [p for p in sorted(base.rglob("*"))
                  if p.is_file() and not (_SKIP & set(p.relative_to(HERE).parts))
                  and p.suffix in (".py", ".c", ".h", ".txt", ".shc", ".json", ".csv", ".npz")]
    return files


def source_hash(folder: str) -> str:
    h = hashlib.sha256()
    for p in _sources(folder):
        h.update(p.relative_to(HERE).as_posix().encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def package_name(model_identifier: str, digest: str) -> str:
    return f"adcs_{model_identifier.lower()}_{digest[:12]}"


def _stage(model_identifier: str, folder: str, digest: str, stage: Path) -> tuple[Path, Path]:
    pkg = stage / package_name(model_identifier, digest)
    for p in _sources(folder):
        dst = pkg / p.relative_to(HERE)
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(p, dst)
    for d in [pkg, *[x for x in pkg.rglob("*") if x.is_dir()]]:
        (d / "__init__.py").touch()
    script = stage / f"{pkg.name}_slave.py"
    # pythonfmu 0.7.0's binary crashes on a second instance unless the slave class in the
    # script defines __init__ itself (it mishandles an inherited one): keep this shape.
    script.write_text(
        f"from {pkg.name}.{folder}.fmu import {model_identifier} as _Slave\n\n\n"
        f"class {model_identifier}(_Slave):\n"
        f"    def __init__(self, **kwargs):\n"
        f"        super().__init__(**kwargs)\n")
    return script, pkg


def _documentation(model_identifier: str, folder: str, interface) -> str:
    readme = (HERE / folder / "README.md")
    text = readme.read_text() if readme.exists() else ""
    rows = "\n".join(
        f"<tr><td><code>{html.escape(n)}</code></td><td>{v.causality}</td><td>{v.type}</td>"
        f"<td>{html.escape(v.unit)}</td><td>{html.escape(str(v.flat_start()[k]) if v.causality != 'output' else '')}</td>"
        f"<td>{html.escape(v.description)}</td></tr>"
        for n, v, k in interface.scalars)
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{model_identifier}</title>"
            "<style>body{font-family:sans-serif;max-width:70em;margin:auto}td,th{border:1px solid #ccc;"
            "padding:2px 6px}table{border-collapse:collapse}pre{white-space:pre-wrap}</style></head><body>"
            f"<h1>{model_identifier}</h1><p>{html.escape(interface.description)}</p>"
            "<h2>Interface</h2><table><tr><th>name</th><th>causality</th><th>type</th><th>unit</th>"
            f"<th>start</th><th>description</th></tr>{rows}</table>"
            f"<h2>Model documentation</h2><pre>{html.escape(text)}</pre></body></html>")


def build_fmu(model_identifier: str, out_dir: Path = DEFAULT_OUT) -> Path:
    from pythonfmu.builder import FmuBuilder

    folder = FMUS[model_identifier]
    digest = source_hash(folder)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{model_identifier}.fmu"
    with tempfile.TemporaryDirectory(prefix="adcs_build_") as tmp:
        stage = Path(tmp) / "stage"
        stage.mkdir()
        script, pkg = _stage(model_identifier, folder, digest, stage)
        raw = Path(tmp) / "raw.fmu"
        sys.path.insert(0, str(stage))
        try:
            FmuBuilder.build_FMU(script, dest=raw, project_files=[pkg])
            slave_cls = getattr(sys.modules[script.stem], model_identifier)
        finally:
            sys.path.remove(str(stage))
        guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"cubesat-adcs/{model_identifier}/{digest}")) + "}"
        from fmus.common.fmi import model_description
        md = model_description(slave_cls.interface, model_identifier, guid,
                               "1970-01-01T00:00:00Z", slave_cls.fmu_version)
        md_bytes = parseString(tostring(md, "UTF-8")).toprettyxml(indent="  ", encoding="UTF-8")
        doc = _documentation(model_identifier, folder, slave_cls.interface).encode()
        # linux64: our loader (fmus/native) in front of pythonfmu's binary, and the model's
        # compiled kernels (their C sources travel in resources/ too); win64 stays pythonfmu's
        from fmus.native.loader import linux64_binaries
        _rewrite(raw, target, {"modelDescription.xml": md_bytes, "documentation/index.html": doc,
                               **linux64_binaries(model_identifier, HERE / folder)})
    return target


def _rewrite(src: Path, dst: Path, replace: dict[str, bytes]):
    """Copy the zip with sorted entries, a fixed date and fixed permissions."""
    entries = {}
    with zipfile.ZipFile(src) as z:
        for info in z.infolist():
            if not info.is_dir() and "__pycache__" not in info.filename:
                entries[info.filename] = z.read(info)
    entries.update(replace)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, _ZIP_DATE)
            info.external_attr = (0o755 if name.startswith("binaries/") else 0o644) << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, entries[name])
    tmp = dst.with_suffix(".fmu.tmp")
    tmp.write_bytes(buf.getvalue())
    tmp.replace(dst)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", choices=[*FMUS, []], help="FMUs to build (default: all)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args(argv)
    for name in args.names or [n for n in FMUS if (HERE / FMUS[n] / "model.py").exists()]:
        print(build_fmu(name, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
