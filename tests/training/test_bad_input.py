"""Bad files and bad output paths through the real ``nbrdf`` command (a subprocess): one line
naming the problem, a non-zero exit, and nothing written. File-system cases run on real
tmpfs mounts (read-only, or nearly full) where the test may mount one."""

from __future__ import annotations

import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from training.formats import merl, save_weights, tensor_file
from training.formats.errors import FormatError
from training.formats.rgl import check_measured

NBRDF = str(Path(sys.executable).with_name("nbrdf"))
RGL_NAME = "acrylic_felt_green_rgb.bsdf"
GGX = "ggx:alpha=0.2,kd=0.3,ks=0.04"


def nbrdf(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "NBRDF_DEBUG"}
    return subprocess.run(
        [NBRDF, *args], capture_output=True, text=True, cwd=cwd, env=env, timeout=300
    )


def one_line_error(result: subprocess.CompletedProcess, command: str) -> str:
    """Assert the run failed with exactly one line on stderr, no traceback, no internal error;
    return that line."""
    assert result.returncode not in (0, None), result.stdout
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(f"nbrdf {command}: error: "), lines[0]
    assert "Traceback" not in result.stderr and "internal error" not in lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def rgl_file(shared_data) -> Path:
    path = shared_data / "rgl-measured" / RGL_NAME
    if not path.is_file():
        pytest.skip(f"{path} not found")
    return path


@pytest.fixture(scope="module")
def good_json(tmp_path_factory, blue_acrylic) -> Path:
    path = tmp_path_factory.mktemp("weights") / "blue-acrylic.nbrdf.json"
    save_weights(blue_acrylic, path)
    return path


@contextmanager
def tmpfs(path: Path, options: str) -> Iterator[Path]:
    """A real tmpfs mounted at ``path`` with ``options`` (``ro``, ``size=64k``); skips the test
    where this process may not mount one."""
    path.mkdir()
    made = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], capture_output=True
    )
    if made.returncode != 0:
        if "ro" in options.split(",") and os.geteuid() != 0:
            path.chmod(0o555)  # a read-only folder stands in for a read-only mount
            try:
                yield path
            finally:
                path.chmod(0o755)
            return
        pytest.skip(f"cannot mount a tmpfs here ({made.stderr.decode().strip()})")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], check=False)


def fill(folder: Path, leave_bytes: int) -> None:
    """Fill ``folder``'s file system until ``leave_bytes`` (rounded to pages) stay free."""
    free = shutil.disk_usage(folder).free
    (folder / "filler").write_bytes(b"\0" * max(0, free - leave_bytes))


def listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


# ---- 1. truncated and damaged RGL measurements ---------------------------------------------


@pytest.mark.parametrize("keep", [400_000, 100_000, 1_000, 30])
def test_truncated_rgl_file_is_refused_before_fitting(rgl_file, tmp_path, keep):
    cut = tmp_path / "t.bsdf"
    cut.write_bytes(rgl_file.read_bytes()[:keep])
    line = one_line_error(
        nbrdf("fit", str(cut), "-o", str(tmp_path / "x.nbrdf.json"), "--max-epochs", "1"), "fit"
    )
    assert str(cut) in line and "truncated" in line
    if keep > 1000:
        assert f"{keep} bytes" in line and str(rgl_file.stat().st_size) in line
    assert listing(tmp_path) == ["t.bsdf"]


def _field_offset(data: bytes, name: str) -> int:
    return tensor_file.parse(data, "x")[name].offset


def test_rgl_values_are_checked(rgl_file):
    data = rgl_file.read_bytes()
    check_measured(tensor_file.parse(data, "x"), "x")
    nan = bytearray(data)
    at = _field_offset(data, "rgb") + 4 * 100
    nan[at : at + 4] = struct.pack("<f", float("nan"))
    with pytest.raises(FormatError, match="'rgb' has 1 NaN or Inf"):
        check_measured(tensor_file.parse(bytes(nan), "x"), "x")
    negative = bytearray(data)
    at = _field_offset(data, "vndf") + 4 * 7
    negative[at : at + 4] = struct.pack("<f", -0.5)
    with pytest.raises(FormatError, match="'vndf' has values in"):
        check_measured(tensor_file.parse(bytes(negative), "x"), "x")
    huge = bytearray(data)
    at = _field_offset(data, "rgb")
    huge[at : at + 4] = struct.pack("<f", 4e37)
    with pytest.raises(FormatError, match="'rgb' has values in"):
        check_measured(tensor_file.parse(bytes(huge), "x"), "x")


def test_rgl_layout_damage_is_refused(rgl_file):
    data = rgl_file.read_bytes()
    with pytest.raises(FormatError, match="trailing bytes"):
        tensor_file.parse(data + bytes(8), "x")
    header_end = _field_offset(data, "version")
    with pytest.raises(FormatError, match="padding"):
        tensor_file.parse(data[: header_end - 1] + b"\1" + data[header_end:], "x")


# ---- 2. and 3. outputs that cannot be written ---------------------------------------------


def test_read_only_output_is_one_line(good_json, tmp_path):
    with tmpfs(tmp_path / "ro", "ro") as ro:
        for out in (f"{ro}/x.nbrdf.bin", f"{ro}/sub/x.nbrdf.bin", f"{ro}/npy/"):
            line = one_line_error(nbrdf("convert", str(good_json), "-o", out), "convert")
            assert "cannot write" in line and ("Read-only" in line or "ermission" in line)
        assert listing(ro) == []


def test_full_file_system_leaves_nothing(good_json, tmp_path):
    with tmpfs(tmp_path / "full", "size=64k") as full:
        fill(full, 3 * 4096)  # room for two or three npy files of six, not a .nbrdf.json
        before = listing(full)
        for out in ("x.nbrdf.json", "npy/"):
            line = one_line_error(
                nbrdf("convert", str(good_json), "-o", f"{full}/{out}"), "convert"
            )
            assert "No space left" in line
        (full / "old").mkdir()  # an existing folder: the files are staged inside it
        line = one_line_error(nbrdf("convert", str(good_json), "-o", str(full / "old")), "convert")
        assert "No space left" in line
        assert listing(full) == sorted([*before, "old"])


def test_output_under_a_file_or_onto_a_folder(good_json, tmp_path):
    (tmp_path / "afile").write_text("x")
    line = one_line_error(
        nbrdf("convert", str(good_json), "-o", str(tmp_path / "afile" / "x.nbrdf.bin")), "convert"
    )
    assert "afile is a file, not a folder" in line
    (tmp_path / "adir.nbrdf.json").mkdir()
    line = one_line_error(
        nbrdf("convert", str(good_json), "-o", str(tmp_path / "adir.nbrdf.json")), "convert"
    )
    assert "adir.nbrdf.json: is a folder" in line
    assert listing(tmp_path / "adir.nbrdf.json") == []


def test_convert_unknown_output_suffix_is_an_error(good_json, tmp_path):
    line = one_line_error(
        nbrdf("convert", str(good_json), "-o", str(tmp_path / "x.xyz")), "convert"
    )
    assert "unknown output format" in line
    assert listing(tmp_path) == []


def test_convert_to_a_folder_writes_the_npy_files(good_json, tmp_path):
    (tmp_path / "existing").mkdir()
    for out in (f"{tmp_path / 'fresh'}/", str(tmp_path / "existing")):
        assert nbrdf("convert", str(good_json), "-o", out).returncode == 0
        assert len(list(Path(out).glob("blue-acrylic_*.npy"))) == 6
        assert not [p for p in Path(out).iterdir() if p.name.startswith(".")]


def test_fit_checks_the_output_before_reading_or_training(tmp_path):
    """Each output is refused with a source that does not exist: the output is looked at
    first, so no fit (tens of seconds) ever runs into a write error at its end."""
    missing = str(tmp_path / "missing.bsdf")
    (tmp_path / "adir.nbrdf.json").mkdir()
    with tmpfs(tmp_path / "ro", "ro") as ro, tmpfs(tmp_path / "full", "size=64k") as full:
        cases = {
            str(tmp_path / "adir.nbrdf.json"): "is a folder",
            str(ro / "x.nbrdf.json"): "cannot write",
            str(full / "x.nbrdf.json"): "no space left",
        }
        for out, problem in cases.items():
            line = one_line_error(nbrdf("fit", missing, "-o", out), "fit")
            assert problem in line and "missing.bsdf" not in line
        assert listing(ro) == [] and listing(full) == []
    line = one_line_error(nbrdf("fit", GGX, "-o", str(tmp_path / "adir.nbrdf.json")), "fit")
    assert "is a folder" in line


# ---- 5. deeply nested JSON ----------------------------------------------------------------


def test_deeply_nested_json_is_one_line(tmp_path):
    deep = tmp_path / "deep.nbrdf.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    for args in (
        ("info", str(deep)),
        ("convert", str(deep), "-o", str(tmp_path / "y.nbrdf.bin")),
        ("fit", str(deep), "-o", str(tmp_path / "y.nbrdf.json"), "--max-epochs", "1"),
    ):
        assert "nested too deeply" in one_line_error(nbrdf(*args), args[0])
    assert listing(tmp_path) == ["deep.nbrdf.json"]


# ---- 8. lenient parsing and long echoes ----------------------------------------------------


@pytest.mark.parametrize(
    "spec, problem",
    [
        ("ggx", "give its parameters"),
        ("ggx:", "give its parameters"),
        ("ggx:alpha=0.1,,", "empty parameter"),
        ("ggx:alpha=1_0", "is not a number"),
        ("ggx:alpha=+0.1", "is not a number"),
        ("ggx:alpha=nan", "is not a number"),
        ("ggx:alpha=0.1,alpha=0.2", "given twice"),
    ],
)
def test_analytic_specs_are_strict(tmp_path, spec, problem):
    line = one_line_error(nbrdf("fit", spec, "-o", str(tmp_path / "x.nbrdf.json")), "fit")
    assert problem in line
    assert listing(tmp_path) == []


def test_long_inputs_are_quoted_short(tmp_path):
    for spec in ("x" * 10_000 + ":a=1", "ggx:kd=" + "/".join(["0.1"] * 5000), "a" * 10_000):
        line = one_line_error(nbrdf("fit", spec, "-o", str(tmp_path / "x.nbrdf.json")), "fit")
        assert len(line) < 400, line[:400]


def test_merl_header_message_has_plain_numbers(tmp_path):
    path = tmp_path / "bad.binary"
    path.write_bytes(struct.pack("<3i", 90, 90, 90) + bytes(merl.FILE_BYTES - 12))
    line = one_line_error(nbrdf("info", str(path)), "info")
    assert "header dims (90, 90, 90), expected (90, 90, 180)" in line and "np." not in line


def test_info_describes_measured_files(rgl_file):
    described = json.loads(nbrdf("info", str(rgl_file)).stdout)
    assert described["description"] == "Green acrylic felt (Edukit A4)"
    assert described["fields"]["rgb"] == [1, 8, 3, 32, 32]


# ---- random truncations and damaged headers of every input format -------------------------
# Random truncations and damaged headers of every real input format, fed to ``nbrdf info``
# and ``nbrdf fit --max-epochs 1`` (subprocesses of the installed command): every run exits
# non-zero with one line naming the file, never a traceback, never an output file.
#
# "Header" is the part of each format that says how to read the rest, where any changed byte
# makes the file invalid: the MERL dims, the tensor-file header of RGL measurements, the HDF5
# signature, the opening keys of ``.nbrdf.json``, and the magic, version, layer count and
# shapes of ``.nbrdf.bin`` (its flags word is left alone: both values of the anisotropy bit
# are valid files, and the format has no checksum).

EXAMPLES = int(os.environ.get("NBRDF_PROPERTY_EXAMPLES", "6"))
"""examples per format and test (each runs two subprocesses); raise it for a deeper search"""


def _merl_table(path: Path) -> None:
    rgb = np.full((merl.N_TH, merl.N_TD, merl.N_PD, 3), 0.05)
    rgb[:, :, :, 1] = 0.04
    merl.MerlTable(rgb, "flat").write(path)


@pytest.fixture(scope="module")
def inputs(
    tmp_path_factory, shared_data, released_dir, blue_acrylic
) -> dict[str, tuple[Path, range]]:
    """format -> (a valid file of it, the byte range of its header)."""
    folder = tmp_path_factory.mktemp("valid")
    files = {}
    _merl_table(folder / "flat.binary")
    files["merl"] = (folder / "flat.binary", range(0, 12))
    rgl = shared_data / "rgl-measured" / RGL_NAME
    data = rgl.read_bytes()
    first_data = min(f.offset for f in tensor_file.parse(data, str(rgl)).values())
    files["rgl"] = (rgl, range(0, first_data))
    files["h5"] = (released_dir / "blue-acrylic.h5", range(0, 8))
    save_weights(blue_acrylic, folder / "blue-acrylic.nbrdf.json")
    opening = len('{"format":"nbrdf","version":1,')
    assert (folder / "blue-acrylic.nbrdf.json").read_bytes()[:opening].endswith(b"1,")
    files["nbrdf.json"] = (folder / "blue-acrylic.nbrdf.json", range(0, opening))
    save_weights(blue_acrylic, folder / "blue-acrylic.nbrdf.bin")
    files["nbrdf.bin"] = (folder / "blue-acrylic.nbrdf.bin", range(0, 8))
    return files


def _layer_table(data: bytes) -> range:
    n_layers = int.from_bytes(data[12:16], "little")
    return range(12, 16 + 8 * n_layers)


def _check(damaged: bytes, name: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / name
        path.write_bytes(damaged)
        out = Path(tmp) / "out.nbrdf.json"
        for args in (("info", str(path)), ("fit", str(path), "-o", str(out), "--max-epochs", "1")):
            line = one_line_error(nbrdf(*args), args[0])
            assert str(path) in line, line
        assert sorted(p.name for p in Path(tmp).iterdir()) == [name]


FORMATS = ["merl", "rgl", "h5", "nbrdf.json", "nbrdf.bin"]
PROPERTY_SETTINGS = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)


@pytest.mark.parametrize("fmt", FORMATS)
@PROPERTY_SETTINGS
@given(draw=st.data())
def test_truncated_files_fail_cleanly(inputs, fmt, draw):
    path, _ = inputs[fmt]
    data = path.read_bytes()
    # a JSON document ends at its closing brace: the newline after it is not part of it
    content = len(data.rstrip()) if fmt == "nbrdf.json" else len(data)
    keep = draw.draw(st.integers(0, content - 1), label="bytes kept")
    _check(data[:keep], path.name)


@pytest.mark.parametrize("fmt", FORMATS)
@PROPERTY_SETTINGS
@given(draw=st.data())
def test_damaged_headers_fail_cleanly(inputs, fmt, draw):
    path, header = inputs[fmt]
    data = bytearray(path.read_bytes())
    positions = list(header) + (list(_layer_table(data)) if fmt == "nbrdf.bin" else [])
    at = draw.draw(st.sampled_from(positions), label="position")
    value = draw.draw(st.integers(0, 255).filter(lambda v: v != data[at]), label="new byte")
    data[at] = value
    _check(bytes(data), path.name)
