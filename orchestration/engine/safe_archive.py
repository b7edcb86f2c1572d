"""Safe extraction of SSP and FMU archives (both are zip files).

`zipfile.extractall` trusts the archive: it sanitises names but follows no size limit, and a
zip made elsewhere can still carry symbolic links, special files or a decompression bomb.
`safe_extract` checks every entry before writing anything and refuses the whole archive if
one entry is unsafe:

  * names: no absolute path ('/x', '//host/x'), no drive letter ('C:x'), no backslash (a
    Windows separator: 'a\\..\\x' escapes there), no '..' component, no NUL, and the
    resolved destination must lie inside the target folder;
  * types: regular files and folders only (a Unix mode in external_attr that says symbolic
    link, device, FIFO or socket is refused); no encrypted entry; no duplicate name;
  * sizes: at most `max_entries` entries and `max_total_bytes` uncompressed in all, counted
    from the declared sizes (checked first, nothing written) and again from the bytes as they
    are decompressed, so a bomb stops at the limit whatever its headers say.

Errors are UnsafeArchiveError (a CosimError: one line naming the archive, the entry and the
reason). Every check but the counted bytes runs before anything is written; if the counted
bytes (or the file system) stop the extraction, the files this call wrote are removed.

`resolve_reference` confines the other way in: a file reference written inside an archive
(an SSD's `source`, RFC 3986 relative to the archive's root) is resolved in the extracted
folder, and said to lie outside it when it is absolute, a file: URI, climbs out with '..' or
leads out through a symbolic link; references no local file stands behind (another scheme, a
host, a query) are refused outright.
"""
from __future__ import annotations

import os
import posixpath
import re
import stat
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from urllib.parse import unquote, urlsplit
from urllib.request import url2pathname

from orchestration.errors import CosimError

MAX_ENTRIES = 10_000
MAX_TOTAL_BYTES = 1 << 30  # 1 GiB: our SSP with three FMUs is about 3 MB uncompressed
_CHUNK = 1 << 20
_DRIVE = re.compile(r"^[A-Za-z]:")


class UnsafeArchiveError(CosimError):
    """An archive, or one of its entries, that safe_extract refuses."""

    def __init__(self, archive, entry: str | None, reason: str):
        self.archive, self.entry, self.reason = str(archive), entry, reason
        where = f"{self.archive}: entry {entry!r}" if entry is not None else self.archive
        super().__init__(f"unsafe archive {where}: {reason}")


def safe_extract(archive, target_dir, *, max_entries: int = MAX_ENTRIES,
                 max_total_bytes: int = MAX_TOTAL_BYTES) -> Path:
    """Extract the zip `archive` into `target_dir` (created if missing) after checking every
    entry; return the target folder. Raises UnsafeArchiveError."""
    target = Path(target_dir)
    target.mkdir(parents=True, exist_ok=True)
    root = target.resolve()
    try:
        z = zipfile.ZipFile(archive)
    except (zipfile.BadZipFile, OSError) as err:
        raise UnsafeArchiveError(archive, None, f"not a readable zip archive ({err})") from None
    with z:
        infos = z.infolist()
        if len(infos) > max_entries:
            raise UnsafeArchiveError(archive, None, f"{len(infos)} entries, more than the limit of {max_entries}")
        declared = 0
        seen = set()
        plan = []
        for info in infos:
            dest = _check_entry(archive, info, root)
            key = PurePosixPath(info.filename.rstrip("/")).as_posix()
            if key in seen:
                raise UnsafeArchiveError(archive, info.filename, "duplicate entry name")
            seen.add(key)
            declared += info.file_size
            if declared > max_total_bytes:
                raise UnsafeArchiveError(archive, info.filename, f"declared uncompressed size exceeds "
                                         f"the limit of {max_total_bytes} bytes")
            plan.append((info, dest))
        written = 0
        created: list[Path] = []
        try:
            for info, dest in plan:
                if info.is_dir():
                    dest.mkdir(parents=True, exist_ok=True)
                    continue
                dest.parent.mkdir(parents=True, exist_ok=True)
                created.append(dest)
                with z.open(info) as src, open(dest, "wb") as dst:
                    while chunk := src.read(_CHUNK):
                        written += len(chunk)
                        if written > max_total_bytes:
                            raise UnsafeArchiveError(archive, info.filename, f"uncompressed data exceeds the "
                                                     f"limit of {max_total_bytes} bytes (a decompression bomb?)")
                        dst.write(chunk)
        except (UnsafeArchiveError, zipfile.BadZipFile, EOFError, NotImplementedError, RuntimeError,
                OSError) as err:
            for p in created:
                p.unlink(missing_ok=True)
            if isinstance(err, UnsafeArchiveError):
                raise
            raise UnsafeArchiveError(archive, info.filename, f"cannot be extracted ({err})") from None
    return target


def _check_entry(archive, info: zipfile.ZipInfo, root: Path) -> Path:
    name = info.filename

    def refuse(reason):
        raise UnsafeArchiveError(archive, name, reason)

    if not name or "\0" in name:
        refuse("empty name or NUL character in the name")
    if "\\" in name:
        refuse("backslash in the name (a Windows path separator)")
    if name.startswith("/"):
        refuse("absolute path")
    if _DRIVE.match(name):
        refuse("drive letter in the name")
    if ".." in name.split("/"):
        refuse("'..' component escapes the target folder")
    mode = info.external_attr >> 16
    if stat.S_ISLNK(mode):
        refuse("symbolic link")
    if stat.S_IFMT(mode) and not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        refuse(f"special file (mode {oct(mode)}): only regular files and folders are allowed")
    if info.flag_bits & 0x1:
        refuse("encrypted entry")
    dest = (root / name).resolve()
    if not dest.is_relative_to(root) or (dest == root and not info.is_dir()):
        refuse(f"resolves to {dest}, not a path inside the target folder {root}")
    return dest



@dataclass(frozen=True)
class Reference:
    uri: str                 # as written
    path: Path               # the file it names
    outside: str | None      # how it leaves the archive; None when inside


def resolve_reference(uri: str, root, archive) -> Reference:
    """The file that the reference `uri`, written in `archive` and relative to its root, names
    in the archive extracted to `root`. Outside references are resolved as if the archive were
    a folder at its own path: `../Plant.fmu` is the file beside it. Raises ValueError (the
    reason) for a reference that names no local file."""
    if not uri or "\0" in uri:
        raise ValueError("is empty or holds a NUL character")
    if "\\" in uri:
        raise ValueError("holds a backslash (a Windows path separator)")
    parts = urlsplit(uri)
    if parts.query or parts.fragment:
        raise ValueError("has a query or fragment: it names no file")
    if _DRIVE.match(uri):
        raise ValueError("starts with a drive letter")
    if parts.scheme == "file":
        if parts.netloc not in ("", "localhost"):
            raise ValueError(f"names the host {parts.netloc!r}")
        named = Path(url2pathname(parts.path))
        if not named.is_absolute():
            raise ValueError("is a file: URI with a relative path")
        return Reference(uri, named, "is a file: URI")
    if parts.scheme:
        raise ValueError(f"has the scheme {parts.scheme!r}: only files can be loaded")
    if parts.netloc:
        raise ValueError(f"names the host {parts.netloc!r}")
    path = unquote(parts.path)
    if path.startswith("/"):
        return Reference(uri, Path(path), "is an absolute path")
    rel = posixpath.normpath(path)
    if rel == ".." or rel.startswith("../"):
        return Reference(uri, Path(os.path.normpath(Path(archive).absolute() / rel)),
                         "climbs out of the archive with '..'")
    inside = Path(root) / rel
    real = inside.resolve()
    if not real.is_relative_to(Path(root).resolve()):
        return Reference(uri, real, "leads out of the archive through a symbolic link")
    return Reference(uri, inside, None)
