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
