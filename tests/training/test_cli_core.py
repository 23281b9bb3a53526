"""The core commands, run as a user runs them (a subprocess of the installed console script)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from training.formats import keras_h5, load_weights

NBRDF = [str(Path(sys.executable).with_name("nbrdf"))]


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory, shared_data):
    d = tmp_path_factory.mktemp("data")
    out = subprocess.run(
        [*NBRDF, "data", "fetch", "--from", str(shared_data), "--data-dir", str(d)],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "159 materials" in out.stdout
    return d


def run(*args, data_dir=None, check=True):
    env = dict(os.environ)
    if data_dir:
        env["NBRDF_DATA_DIR"] = str(data_dir)
    return subprocess.run([*NBRDF, *args], capture_output=True, text=True, env=env, check=check)


def test_materials_lists_159(data_dir):
    rows = json.loads(run("materials", "--json", data_dir=data_dir).stdout)
    assert len(rows) == 159
    assert {r["database"] for r in rows} == {"merl", "rgl", "nielsen"}
    assert run("materials", data_dir=data_dir).stdout.strip().endswith("159 materials")


def test_convert_reproduces_released_network_exactly(data_dir, tmp_path):
    h5 = data_dir / "nbrdf" / "merl" / "blue-acrylic.h5"
    out = tmp_path / "x.nbrdf.json"
    run("convert", str(h5), "-o", str(out))
    a, b = keras_h5.read(h5), load_weights(out)
    x = np.random.default_rng(0).uniform(-1, 1, (1000, 6)).astype(np.float32)
    np.testing.assert_array_equal(a.raw(x), b.raw(x))
    for (w1, b1), (w2, b2) in zip(a.layers, b.layers):
        np.testing.assert_array_equal(w1, w2)
        np.testing.assert_array_equal(b1, b2)


def test_convert_by_name_to_bin_and_npy(data_dir, tmp_path):
    run("convert", "gold-paint", "-o", str(tmp_path / "g.nbrdf.bin"), data_dir=data_dir)
    assert (tmp_path / "g.nbrdf.bin").stat().st_size == 2740
    run("convert", "gold-paint", "-o", str(tmp_path) + "/npy/", data_dir=data_dir)
    assert len(list((tmp_path / "npy").glob("gold-paint_*.npy"))) == 6


def test_info_and_errors(data_dir, tmp_path):
    info = json.loads(run("info", "chrome", data_dir=data_dir).stdout)
    assert info["n_weights"] == 675 and info["hidden"] == [21, 21]
    bad = run("info", "no-such-material", data_dir=data_dir, check=False)
    assert bad.returncode == 1 and "no-such-material" in bad.stderr
    traversal = run("info", "..", data_dir=data_dir, check=False)
    assert traversal.returncode == 1 and "Traceback" not in traversal.stderr
    garbage = tmp_path / "g.h5"
    garbage.write_bytes(b"xx")
    res = run("convert", str(garbage), "-o", str(tmp_path / "o.nbrdf.json"), check=False)
    assert res.returncode == 1 and "g.h5" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "o.nbrdf.json").exists()


def test_every_argument_has_help():
    """``nbrdf COMMAND --help`` explains every option and positional of every command."""
    import argparse

    from training.cli import LAB_COMMANDS, build_parser

    undocumented = []

    def walk(parser: argparse.ArgumentParser, path: list[str]) -> None:
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    if name not in LAB_COMMANDS:
                        walk(sub, [*path, name])
            elif not isinstance(action, argparse._HelpAction | argparse._VersionAction):
                if not action.help:
                    names = action.option_strings or [action.dest]
                    undocumented.append(" ".join([*path, *names]))

    walk(build_parser(), ["nbrdf"])
    assert not undocumented
