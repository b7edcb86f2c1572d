"""Hostile archives: orchestration.safe_archive.safe_extract refuses zips that would write
outside the target folder, carry links or special files, or decompress without bound, with
an error naming the archive and the entry; it extracts our own FMUs and SSP byte for byte."""
from __future__ import annotations

import os
import stat
import struct
import zipfile
from pathlib import Path

import pytest

from fmu_harness import ROOT, fmu_path
from orchestration.errors import CosimError
from orchestration.safe_archive import MAX_ENTRIES, MAX_TOTAL_BYTES, UnsafeArchiveError, safe_extract

SSP = ROOT / "build" / "ssp" / "CubeSatADCS.ssp"


def make_zip(path: Path, entries, compression=zipfile.ZIP_DEFLATED) -> Path:
    """entries: (name, data) or (ZipInfo, data)."""
    with zipfile.ZipFile(path, "w", compression) as z:
        for name, data in entries:
            info = name if isinstance(name, zipfile.ZipInfo) else zipfile.ZipInfo(name)
            info.compress_type = compression
            z.writestr(info, data)
    return path


def refused(archive: Path, target: Path, entry, reason: str, **limits) -> UnsafeArchiveError:
    with pytest.raises(UnsafeArchiveError) as err:
        safe_extract(archive, target, **limits)
    e = err.value
    assert isinstance(e, CosimError)
    assert e.entry == entry and reason in e.reason
    assert str(archive) in str(e) and (entry is None or repr(entry) in str(e))
    return e


def files_under(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.is_file())


# ---------------------------------------------------------------- our own archives
@pytest.mark.parametrize("archive", ["Plant", "Sensors", "AdcsFsw", "ssp"])
def test_extracts_our_fmus_and_ssp_byte_for_byte(archive, tmp_path):
    path = SSP if archive == "ssp" else fmu_path(archive)
    if not path.exists():
        pytest.skip(f"{path} not built")
    out = safe_extract(path, tmp_path / "x")
    with zipfile.ZipFile(path) as z:
        names = [i.filename for i in z.infolist() if not i.is_dir()]
        for name in names:
            assert (out / name).read_bytes() == z.read(name)
    assert len(files_under(out)) == len(names)


# ---------------------------------------------------------------- names escaping the target
@pytest.mark.parametrize("name, reason", [
    ("../evil.txt", "'..' component"),
    ("resources/../../evil.txt", "'..' component"),
    ("..", "'..' component"),
    ("/tmp/evil.txt", "absolute path"),
    ("//server/share/evil.txt", "absolute path"),
    ("C:/Windows/evil.txt", "drive letter"),
    ("c:evil.txt", "drive letter"),
    ("..\\evil.txt", "backslash"),
    ("resources\\..\\..\\evil.txt", "backslash"),
])
def test_refuses_names_that_escape_the_target(name, reason, tmp_path):
    archive = make_zip(tmp_path / "evil.zip", [("modelDescription.xml", b"<x/>"), (name, b"pwned")])
    target = tmp_path / "out"
    refused(archive, target, name, reason)
    assert files_under(target) == []          # checked before anything is written
    assert not (tmp_path / "evil.txt").exists()


def test_refuses_an_entry_that_resolves_through_a_link_already_in_the_target(tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    target = tmp_path / "out"
    target.mkdir()
    (target / "resources").symlink_to(outside)
    archive = make_zip(tmp_path / "a.zip", [("resources/evil.txt", b"pwned")])
    refused(archive, target, "resources/evil.txt", "not a path inside the target folder")
    assert list(outside.iterdir()) == []


# ---------------------------------------------------------------- entry types
def _with_mode(name: str, mode: int) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name)
    info.create_system = 3  # Unix: the high 16 bits of external_attr are st_mode
    info.external_attr = mode << 16
    return info


def test_refuses_symbolic_links(tmp_path):
    link = _with_mode("resources/passwd", stat.S_IFLNK | 0o777)
    archive = make_zip(tmp_path / "link.zip", [("modelDescription.xml", b"<x/>"), (link, b"/etc/passwd")])
    refused(archive, tmp_path / "out", "resources/passwd", "symbolic link")
    assert not (tmp_path / "out" / "resources" / "passwd").exists()


@pytest.mark.parametrize("kind", [stat.S_IFIFO, stat.S_IFCHR, stat.S_IFBLK, stat.S_IFSOCK])
def test_refuses_special_files(kind, tmp_path):
    archive = make_zip(tmp_path / "dev.zip", [(_with_mode("dev", kind | 0o644), b"")])
    refused(archive, tmp_path / "out", "dev", "special file")


def test_accepts_unix_modes_of_regular_files_and_folders(tmp_path):
    archive = make_zip(tmp_path / "ok.zip", [(_with_mode("bin/", stat.S_IFDIR | 0o755), b""),
                                             (_with_mode("bin/run.sh", stat.S_IFREG | 0o755), b"#!/bin/sh\n")])
    out = safe_extract(archive, tmp_path / "out")
    assert (out / "bin" / "run.sh").read_bytes() == b"#!/bin/sh\n"
    assert not (out / "bin" / "run.sh").is_symlink()


def _patch_headers(path: Path, local_offset: int, central_offset: int, value: bytes):
    """Overwrite one field of every local header and central-directory record of a zip."""
    data = bytearray(path.read_bytes())
    for sig, offset in ((b"PK\x03\x04", local_offset), (b"PK\x01\x02", central_offset)):
        i = data.find(sig)
        while i >= 0:
            data[i + offset:i + offset + len(value)] = value
            i = data.find(sig, i + 4)
    path.write_bytes(bytes(data))


def test_refuses_duplicate_and_encrypted_entries(tmp_path):
    with pytest.warns(UserWarning, match="Duplicate name"):
        dup = make_zip(tmp_path / "dup.zip", [("a.txt", b"1"), ("a.txt", b"2")])
    refused(dup, tmp_path / "o1", "a.txt", "duplicate entry name")
    archive = make_zip(tmp_path / "enc.zip", [("secret.bin", b"\0" * 16)], zipfile.ZIP_STORED)
    _patch_headers(archive, 6, 8, struct.pack("<H", 0x1))   # general-purpose flag bit 0: encrypted
    refused(archive, tmp_path / "o2", "secret.bin", "encrypted")


def test_refuses_a_file_that_is_not_a_zip(tmp_path):
    bogus = tmp_path / "Plant.fmu"
    bogus.write_bytes(b"MZ not a zip at all" * 10)
    refused(bogus, tmp_path / "out", None, "not a readable zip archive")
    refused(tmp_path / "missing.fmu", tmp_path / "out", None, "not a readable zip archive")


# ---------------------------------------------------------------- sizes: bombs and floods
def test_refuses_too_many_entries(tmp_path):
    archive = make_zip(tmp_path / "flood.zip", [(f"f{i}", b"") for i in range(11)])
    refused(archive, tmp_path / "o1", None, "11 entries, more than the limit of 10", max_entries=10)
    assert len(files_under(safe_extract(archive, tmp_path / "o2", max_entries=11))) == 11
    assert MAX_ENTRIES >= 1000


def test_refuses_a_decompression_bomb_before_writing(tmp_path):
    """64 MiB of zeros deflate to ~64 KiB (ratio ~1000): refused on the declared size, nothing
    written; the same archive passes with the limit raised above its size."""
    archive = make_zip(tmp_path / "bomb.zip", [("a.bin", b"\0" * (32 << 20)), ("b.bin", b"\0" * (32 << 20))])
    assert archive.stat().st_size < 200_000
    target = tmp_path / "out"
    refused(archive, target, "b.bin", "declared uncompressed size exceeds the limit of 50000000 bytes",
            max_total_bytes=50_000_000)
    assert files_under(target) == []
    assert MAX_TOTAL_BYTES >= 100 << 20   # the default leaves room for real FMUs




def test_a_bomb_that_lies_in_its_headers_stops_at_the_declared_size(tmp_path):
    """Headers declaring 100 bytes for 8 MiB: the limit check passes, decompression stops at
    the declared size and the CRC fails; the partial file is removed."""
    archive = make_zip(tmp_path / "liar.zip", [("big.bin", b"\0" * (8 << 20))])
    _patch_headers(archive, 22, 24, struct.pack("<I", 100))   # uncompressed-size fields
    target = tmp_path / "out"
    refused(archive, target, "big.bin", "cannot be extracted", max_total_bytes=1000)
    assert files_under(target) == []


def test_error_message_is_one_line_naming_archive_entry_and_reason(tmp_path):
    archive = make_zip(tmp_path / "evil.ssp", [("../x", b"")])
    err = refused(archive, tmp_path / "out", "../x", "'..' component")
    text = str(err)
    assert "\n" not in text
    assert text == f"unsafe archive {archive}: entry '../x': '..' component escapes the target folder"


def test_target_folder_is_created_and_returned(tmp_path):
    archive = make_zip(tmp_path / "ok.zip", [("a/b/c.txt", b"abc"), ("d.txt", b"d")])
    out = safe_extract(archive, tmp_path / "new" / "deep")
    assert out == tmp_path / "new" / "deep"
    assert (out / "a" / "b" / "c.txt").read_bytes() == b"abc" and (out / "d.txt").read_bytes() == b"d"
    assert set(os.listdir(out)) == {"a", "d.txt"}
