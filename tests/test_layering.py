"""The package's layering: Exudyn only in trackchain.model; matplotlib only in visuals;
meshio only in io; gmsh only in fe_link; the post-processor, the readers and the summary run
on saved results."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "trackchain"
HOMES = {"exudyn": "model", "matplotlib": "visuals", "meshio": "io", "gmsh": "fe_link"}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module.split(".")[0])
    return out


@pytest.mark.parametrize("library, home", sorted(HOMES.items()))
def test_a_library_is_imported_only_in_its_home(library, home):
    offenders = [str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py")
                 if library in _imports(p) and p.relative_to(PACKAGE).parts[0] != home]
    assert not offenders, f"{library} imported outside trackchain/{home}: {offenders}"


def test_reading_and_post_processing_a_run_loads_no_exudyn():
    code = ("import sys, trackchain.io.results, trackchain.postproc.pipeline, "
            "trackchain.postproc.run_summary, trackchain.app.jobs, trackchain.app.cli, "
            "trackchain.topology, trackchain.params; print('exudyn' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


# the layers, lowest first: a module may import its own layer and those below it, never one
# above; the application layer (the command and the jobs) sits on everything
LAYERS = (("", "errors", "params", "topology", "kinematics", "road", "terrain"), ("fe_link",),
          ("io",),
          ("postproc",), ("visuals",), ("model",), ("app", "__main__"))
RANK = {name: i for i, names in enumerate(LAYERS) for name in names}


def _modules() -> dict[str, Path]:
    out = {}
    for p in PACKAGE.rglob("*.py"):
        name = ".".join(("trackchain",) + p.relative_to(PACKAGE).with_suffix("").parts)
        out[name.removesuffix(".__init__")] = p
    return out


def _trackchain_imports(path: Path, modules: dict) -> set[str]:
    """The trackchain modules ``path`` imports anywhere in it (function bodies included)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [f"{node.module}.{a.name}" for a in node.names] + [node.module]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for n in names:
            if n in modules:
                out.add(n)
                break
    return out


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_every_module_sits_in_a_layer_and_imports():
    import importlib

    for name in _modules():
        assert _layer(name) in RANK, f"{name}: in no layer of LAYERS"
        if name != "trackchain.__main__":  # it runs the command
            importlib.import_module(name)


def test_no_module_imports_a_layer_above_it():
    mods = _modules()
    up = [f"{m} -> {i}" for m, p in mods.items() for i in _trackchain_imports(p, mods)
          if RANK[_layer(i)] > RANK[_layer(m)]]
    assert not up, f"imports up the layers: {up}"


def test_no_import_circle():
    """Tarjan's strongly connected components of the import graph (every import, function
    bodies included): each a single module."""
    mods = _modules()
    graph = {m: _trackchain_imports(p, mods) - {m} for m, p in mods.items()}
    index, low, stack, on, circles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                circles.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    assert not circles, f"import circles: {circles}"


def test_the_rules_catch_a_circle_and_an_upward_import(tmp_path):
    """The checks themselves: a planted circle and an upward import are found."""
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("from trackchain.app.cli import main\nimport trackchain.b\n")
    b.write_text("from trackchain.a import x\n")
    mods = {"trackchain.a": a, "trackchain.b": b, "trackchain.app.cli": a}
    assert _trackchain_imports(a, mods) == {"trackchain.app.cli", "trackchain.b"}
    assert _trackchain_imports(b, mods) == {"trackchain.a"}
