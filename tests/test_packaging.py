"""What a user checks first: the licence, the citation, the pinned versions the installs use,
the version flag."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from importlib.metadata import version
from pathlib import Path

import yaml

from tests.support import REPO

PINNED = ("torch", "mitsuba", "drjit", "numpy", "scikit-learn", "scikit-image", "scipy", "h5py")


def _constraints() -> dict[str, str]:
    pins = {}
    for line in (REPO / "constraints.txt").read_text().splitlines():
        if line and not line.startswith("#"):
            name, _, pinned = line.partition("==")
            pins[name.lower().replace("_", "-")] = pinned
    return pins


def test_licence_is_the_declared_mit():
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert project["license"] == {"text": "MIT"}
    assert (REPO / "LICENSE").read_text().startswith("MIT License")


def test_citation_cites_the_paper_and_the_project():
    cff = yaml.safe_load((REPO / "CITATION.cff").read_text())
    assert cff["title"] == "nbrdf-explorer" and cff["license"] == "MIT"
    paper = cff["preferred-citation"]
    assert paper["doi"] == "10.1111/cgf.14335" and paper["year"] == 2021
    assert [a["family-names"] for a in paper["authors"]][0] == "Sztrajman"


def test_installs_use_the_constraints_and_run_on_them():
    pins = _constraints()
    for name in PINNED:
        assert pins[name] == version(name), (
            f"{name}: installed {version(name)}, pinned {pins[name]}"
        )
    assert "-c constraints.txt" in (REPO / "scripts" / "install.sh").read_text()
    assert "constraints.txt" in (REPO / "docker" / "Dockerfile").read_text()


def test_version_flag():
    nbrdf = str(Path(sys.executable).with_name("nbrdf"))
    out = subprocess.run([nbrdf, "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == f"nbrdf {version('nbrdf-explorer')}"
