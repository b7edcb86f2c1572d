"""Hostile archives: orchestration.engine.safe_archive.safe_extract refuses zips that would write
outside the target folder, carry links or special files, or decompress without bound, with
an error naming the archive and the entry; it extracts our own FMUs and SSP byte for byte.
An SSP whose SSD refers to a file outside it (a component's FMU, a parameter set, a signal
dictionary, an icon) is refused with one line naming the element and the reference, unless
--allow-outside-sources, which a run's summary.json records with the paths."""
from __future__ import annotations

import json
import os
import re
import stat
import struct
import zipfile
from pathlib import Path

import pytest

from orchestration.errors import CosimError
from orchestration.engine.safe_archive import (MAX_ENTRIES, MAX_TOTAL_BYTES, UnsafeArchiveError, resolve_reference,
                                        safe_extract)
from support.fmu_harness import ROOT, fmu_path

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


# ---------------------------------------------------------------- references leaving the archive
@pytest.mark.parametrize("uri, path", [
    ("resources/Plant.fmu", "resources/Plant.fmu"),
    ("./resources/../resources/Plant.fmu", "resources/Plant.fmu"),
    ("resources/Plant%20v2.fmu", "resources/Plant v2.fmu"),
    ("a%2e%2e/Plant.fmu", "a../Plant.fmu"),            # a name, not a '..' segment
])
def test_references_inside_the_archive(uri, path, tmp_path):
    ref = resolve_reference(uri, tmp_path / "root", tmp_path / "x.ssp")
    assert ref.outside is None and ref.path == tmp_path / "root" / path


@pytest.mark.parametrize("uri, reason, named", [
    ("resources/../../x/Plant.fmu", "climbs out of the archive with '..'", "{tmp}/x/Plant.fmu"),
    ("resources/../../../../../../../../x/Plant.fmu", "climbs out", "/x/Plant.fmu"),
    ("%2e%2e/Plant.fmu", "climbs out", "{tmp}/Plant.fmu"),          # percent-encoded dots decode
    ("/x/Plant.fmu", "is an absolute path", "/x/Plant.fmu"),
    ("file:///x/Plant.fmu", "is a file: URI", "/x/Plant.fmu"),
    ("file://localhost/x/Plant.fmu", "is a file: URI", "/x/Plant.fmu"),
])
def test_references_outside_the_archive_say_how_and_where(uri, reason, named, tmp_path):
    """Outside references are resolved as if the archive x.ssp were a folder: '../Plant.fmu'
    is the file beside it."""
    ref = resolve_reference(uri, tmp_path / "root", tmp_path / "x.ssp")
    assert reason in ref.outside and ref.path == Path(named.format(tmp=tmp_path))


@pytest.mark.parametrize("uri, reason", [
    ("http://example.com/Plant.fmu", "scheme 'http'"), ("https://example.com/Plant.fmu", "scheme 'https'"),
    ("//server/share/Plant.fmu", "names the host 'server'"), ("file://server/x/Plant.fmu", "names the host"),
    ("file:x/Plant.fmu", "relative path"), ("C:/x/Plant.fmu", "drive letter"),
    ("resources\\..\\..\\Plant.fmu", "backslash"), ("Plant.fmu#frag", "fragment"), ("", "empty"),
])
def test_references_that_name_no_local_file_are_refused(uri, reason, tmp_path):
    with pytest.raises(ValueError, match=re.escape(reason)):
        resolve_reference(uri, tmp_path / "root", tmp_path / "x.ssp")


def test_a_reference_through_a_link_in_the_folder_is_outside(tmp_path):
    """safe_extract writes no links, but the check does not rely on it."""
    (tmp_path / "root").mkdir()
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "root" / "resources").symlink_to(tmp_path / "elsewhere")
    ref = resolve_reference("resources/Plant.fmu", tmp_path / "root", tmp_path / "x.ssp")
    assert "symbolic link" in ref.outside and ref.path == tmp_path / "elsewhere" / "Plant.fmu"


PLANT = 'source="resources/Plant.fmu"'
HOSTILE_SOURCES = {   # case -> (SSD edit with {dir} = a folder outside the SSP, words of the refusal)
    "component up and out": (lambda t, d: t.replace(PLANT, f'source="resources/../../../../../../../..{d}/Plant.fmu"'),
                             ["component plant: source 'resources/../../../../../../../..{dir}/Plant.fmu'",
                              "climbs out", "it names {dir}/Plant.fmu, outside the SSP", "--allow-outside-sources"]),
    "component absolute": (lambda t, d: t.replace(PLANT, f'source="{d}/Plant.fmu"'),
                           ["component plant: source '{dir}/Plant.fmu' is an absolute path", "{dir}/Plant.fmu"]),
    "component file URI": (lambda t, d: t.replace(PLANT, f'source="file://{d}/Plant.fmu"'),
                           ["component plant: source 'file://{dir}/Plant.fmu' is a file: URI"]),
    "parameter set up and out": (lambda t, d: t.replace('source="CONASAT_plant.ssv"', 'source="../CONASAT_plant.ssv"'),
                                 ["component plant: parameter binding: source '../CONASAT_plant.ssv'", "climbs out"]),
    "parameter mapping": (lambda t, d: t.replace('<ssd:ParameterBinding source="CONASAT_plant.ssv"/>',
                                                 '<ssd:ParameterBinding source="CONASAT_plant.ssv"><ssd:ParameterMapping '
                                                 'source="../../map.ssm"/></ssd:ParameterBinding>'),
                          ["component plant: parameter mapping: source '../../map.ssm' climbs out"]),
    "signal dictionary": (lambda t, d: t.replace("</ssd:Connections>", '</ssd:Connections><ssd:SignalDictionaries>'
                                                 f'<ssd:SignalDictionary name="bus" source="{d}/bus.ssb"/></ssd:SignalDictionaries>'),
                          ["signal dictionary bus: source '{dir}/bus.ssb' is an absolute path"]),
    "icon": (lambda t, d: _in_plant(t, 'y2="120.0"/>', 'y2="120.0" iconSource="../icon.png"/>'),
             ["component plant: icon: iconSource '../icon.png' climbs out"]),
}


def _in_plant(text, old, new):
    from support.reliability_system import in_component
    return in_component(text, "plant", old, new)


@pytest.fixture(scope="module")
def outside(tmp_path_factory):
    """A folder outside the SSPs holding Plant.fmu; the SSPs in its folder ssps/, beside the
    CONASAT plant set that '../CONASAT_plant.ssv' names."""
    d = tmp_path_factory.mktemp("outside")
    (d / "ssps").mkdir()
    with zipfile.ZipFile(SSP) as z:
        (d / "Plant.fmu").write_bytes(z.read("resources/Plant.fmu"))
        (d / "ssps" / "CONASAT_plant.ssv").write_bytes(z.read("CONASAT_plant.ssv"))
    return d


def _hostile_ssp(case, outside) -> Path:
    from support.reliability_system import altered_ssp
    edit = HOSTILE_SOURCES[case][0]
    return altered_ssp(outside / "ssps" / f"{case.replace(' ', '_')}.ssp", ssd=lambda t: edit(t, str(outside)))


@pytest.mark.skipif(not SSP.exists(), reason="build/ssp/CubeSatADCS.ssp not built")
@pytest.mark.parametrize("case", list(HOSTILE_SOURCES))
def test_an_ssp_whose_references_leave_it_is_refused(case, outside, tmp_path, capsys):
    from support.reliability_system import cli, one_error_line
    ssp = _hostile_ssp(case, outside)
    out = tmp_path / "out"
    rc, _, err = cli(capsys, "run", "conasat-nominal", "--stop", "1", "--ssp", ssp, "--out", out, "--quiet")
    one_error_line(rc, err, f"{ssp}: ", *(w.format(dir=outside) for w in HOSTILE_SOURCES[case][1]))
    assert not out.exists()


@pytest.mark.skipif(not SSP.exists(), reason="build/ssp/CubeSatADCS.ssp not built")
def test_allow_outside_sources_loads_them_and_the_summary_says_which(outside, tmp_path, capsys):
    """The issue's case, allowed: the plant comes from the folder outside, the CONASAT plant set
    from beside the SSP ('../' of a reference in x.ssp is x.ssp's folder); the run completes, warns once per reference, and summary.json records
    the option and the paths. Without the option the same SSP is refused (above)."""
    from orchestration.api import run_scenario
    from orchestration.ssp.ssd import OutsideReferenceError
    from orchestration.ssp.system import load_system
    from support.reliability_system import altered_ssp, cli
    ssp = altered_ssp(outside / "ssps" / "both.ssp", ssd=lambda t: HOSTILE_SOURCES["parameter set up and out"][0](
        HOSTILE_SOURCES["component up and out"][0](t, str(outside)), None))
    rc, _, err = cli(capsys, "run", "conasat-nominal", "--stop", "1", "--ssp", ssp, "--out", tmp_path / "out",
                     "--quiet", "--no-plots", "--allow-outside-sources")
    assert rc == 0, err
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["complete"] and s["allow_outside_sources"] is True
    assert [(o["element"], o["path"]) for o in s["outside_sources"]] == [
        ("component plant", str(outside / "Plant.fmu")),
        ("component plant: parameter binding", str(outside / "ssps" / "CONASAT_plant.ssv"))]
    assert err.count("adcs-cosim: warning: component plant") == 2 and "outside the SSP" in err
    r = run_scenario("conasat-nominal", stop_time=1.0, out_dir=tmp_path / "api", plots=False)
    assert r.summary["allow_outside_sources"] is False and r.summary["outside_sources"] == []
    with pytest.raises(OutsideReferenceError):    # what an API caller catches to ask the user
        load_system(ssp)


@pytest.mark.skipif(not SSP.exists(), reason="build/ssp/CubeSatADCS.ssp not built")
def test_a_remote_source_is_refused_even_when_outside_sources_are_allowed(outside, tmp_path):
    from orchestration.ssp.system import load_system
    from support.reliability_system import altered_ssp
    ssp = altered_ssp(tmp_path / "http.ssp", ssd=lambda t: t.replace(PLANT, 'source="https://example.com/Plant.fmu"'))
    with pytest.raises(CosimError, match=re.escape(f"{ssp}: component plant: source "
                                                   "'https://example.com/Plant.fmu' has the scheme 'https'")):
        load_system(ssp, allow_outside_sources=True)


@pytest.mark.skipif(not SSP.exists(), reason="build/ssp/CubeSatADCS.ssp not built")
def test_a_source_that_is_a_link_in_the_archive_is_refused(tmp_path):
    from orchestration.ssp.system import load_system
    from support.reliability_system import altered_ssp
    ssp = altered_ssp(tmp_path / "link.ssp", drop=("resources/Plant.fmu",))
    with zipfile.ZipFile(ssp, "a") as z:
        z.writestr(_with_mode("resources/Plant.fmu", stat.S_IFLNK | 0o777), "/etc/Plant.fmu")
    with pytest.raises(UnsafeArchiveError, match="entry 'resources/Plant.fmu': symbolic link"):
        load_system(ssp)


@pytest.mark.skipif(not SSP.exists(), reason="build/ssp/CubeSatADCS.ssp not built")
def test_a_component_name_is_not_a_path(tmp_path):
    """A component named '../../x' (the SSD's text) once chose the folder its FMU was
    extracted to: now the folders are numbered, and nothing lands beside the temporary one."""
    from orchestration.ssp.system import load_system
    from support.reliability_system import altered_ssp
    evil = f"../../adcs-evil-{os.getpid()}"
    ssp = altered_ssp(tmp_path / "name.ssp", ssd=lambda t: t.replace('"plant"', f'"{evil}"'))
    with load_system(ssp) as system:
        unzip = system.components[evil].unzip_dir
        assert unzip.resolve().is_relative_to(system.root.resolve())
        assert not (system.root / "fmus" / evil).exists()
