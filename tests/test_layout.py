"""The house's shape: no import cycles between modules, nothing but the command
line imports ``heteroswarm``, and the shared modules stay free of numba."""

import ast
import subprocess
import sys
from pathlib import Path

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("abm", "evolve", "analysis", "robots_firmware", "heteroswarm")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def project_modules() -> dict[str, Path]:
    return {module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}


def imports_of(path: Path, modules) -> set[str]:
    """Project modules that ``path`` imports anywhere (top level or inside functions)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            # "from a.b import c": a.b.c if it is a module, else a.b
            names = [f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules
                     else node.module for a in node.names]
        else:
            continue
        out |= {n for n in names if n in modules}
    return out


def import_graph():
    modules = project_modules()
    return {m: imports_of(p, modules) - {m} for m, p in modules.items()}


def test_no_two_modules_import_each_other_directly_or_through_others():
    graph = import_graph()
    names = sorted(graph)
    index = {n: i for i, n in enumerate(names)}
    rows, cols = [], []
    for m, deps in graph.items():
        for d in deps:
            rows.append(index[m])
            cols.append(index[d])
    adj = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(names), len(names)))
    n, labels = connected_components(adj, directed=True, connection="strong")
    cycles = [sorted(names[i] for i in np.flatnonzero(labels == c))
              for c in range(n) if np.sum(labels == c) > 1]
    assert cycles == []


def test_only_the_command_line_imports_heteroswarm():
    graph = import_graph()
    offenders = {m: sorted(d for d in deps if d.split(".")[0] == "heteroswarm")
                 for m, deps in graph.items() if not m.startswith("heteroswarm")}
    assert {m: d for m, d in offenders.items() if d} == {}
    grep = subprocess.run(["grep", "-rE", r"from heteroswarm|import heteroswarm", "abm",
                           "evolve", "analysis", "robots_firmware"], cwd=ROOT,
                          capture_output=True, text=True)
    assert grep.stdout == ""


def test_the_ga_and_the_shared_modules_import_without_numba():
    code = ("import sys, abm.seeding, abm.stats, abm.io, abm.fields, abm.worlds, "
            "evolve.loop, evolve.rundir, evolve.state\n"
            "print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True)
    assert out.stdout.strip() == "False"
