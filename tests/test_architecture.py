"""The layering the project promises (docs/architecture.md), checked on the source: imports
point one way (benchmarks -> server -> training), with no cycles, and the product packages
neither import the lab nor read or write its results."""

from __future__ import annotations

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PRODUCT = ("training", "server")


def _modules() -> dict[str, Path]:
    mods = {}
    for pkg in (*PRODUCT, "benchmarks"):
        for path in (REPO / pkg).rglob("*.py"):
            name = ".".join(path.relative_to(REPO).with_suffix("").parts)
            mods[name.removesuffix(".__init__")] = path
    return mods


def _imports(path: Path) -> set[str]:
    """Every module named by an import statement of the file, also inside functions."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
    return names


def test_no_import_cycles():
    mods = _modules()
    graph = {m: {t for t in _imports(p) if t in mods and t != m} for m, p in mods.items()}
    done: set[str] = set()

    def visit(node: str, path: list[str]) -> None:
        if node in path:
            raise AssertionError("import cycle: " + " -> ".join(path[path.index(node) :] + [node]))
        if node in done:
            return
        for nxt in sorted(graph[node]):
            visit(nxt, [*path, node])
        done.add(node)

    for m in sorted(graph):
        visit(m, [])


def test_dependencies_point_one_way():
    """training never imports server, fastapi, moderngl or the lab (``nbrdf bench-*`` hands over
    to ``python -m benchmarks`` in ``training.cli.run_lab`` alone); server never the lab."""
    allowed_lab_import = {REPO / "training" / "cli.py"}
    for name, path in _modules().items():
        roots = {i.split(".")[0] for i in _imports(path)}
        if name.startswith("training"):
            assert not roots & {"server", "fastapi", "moderngl", "starlette"}, name
        if name.startswith(PRODUCT) and path not in allowed_lab_import:
            assert "benchmarks" not in roots, name


def test_product_code_does_not_touch_benchmark_results():
    for pkg in PRODUCT:
        for path in (REPO / pkg).rglob("*.py"):
            text = path.read_text()
            assert "benchmarks/results" not in text, path
            assert '"benchmarks" / "results"' not in text, path


def test_runtime_imports_are_runtime_dependencies():
    """Every third-party module that training/ or server/ imports comes from a distribution in
    ``[project] dependencies`` (not only the dev extras)."""
    import re
    import sys
    import tomllib
    from importlib.metadata import packages_distributions

    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    declared = {
        re.split(r"[<>=!~;\[ ]", d, maxsplit=1)[0].lower().replace("_", "-")
        for d in project["dependencies"]
    }
    providers = packages_distributions()
    missing = {}
    for name, path in _modules().items():
        if not name.startswith(PRODUCT):
            continue
        for imported in _imports(path):
            root = imported.split(".")[0]
            if root in sys.stdlib_module_names or root in (*PRODUCT, "benchmarks"):
                continue
            dists = {d.lower().replace("_", "-") for d in providers.get(root, [root])}
            if not dists & declared:
                missing.setdefault(root, name)
    assert not missing, f"imported but not runtime dependencies: {missing}"


def test_every_setting_is_documented():
    """Each ``NBRDF_*`` variable the code reads, and each server setting, appears in the docs."""
    import re

    from server.settings import Settings

    code = "".join(
        p.read_text()
        for pkg in (*PRODUCT, "scripts", "docker")
        for p in (REPO / pkg).rglob("*")
        if p.suffix in (".py", ".sh", ".yaml", "") and p.is_file()
    )
    read = set(re.findall(r"environ(?:\.get)?\(\s*\"(NBRDF_[A-Z0-9_]+)\"", code))
    read |= set(re.findall(r"\$\{?(NBRDF_[A-Z0-9_]+)", code))
    read |= {f"NBRDF_{name.upper()}" for name in Settings.model_fields}
    docs = "".join(p.read_text() for p in (REPO / "docs").glob("*.md"))
    assert read and not {v for v in read if v not in docs}
