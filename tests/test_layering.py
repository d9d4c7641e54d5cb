"""The package's layering: Exudyn only in trackchain.model; matplotlib only in visuals;
meshio only in io; the post-processor, the readers and the summary run on saved results."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "trackchain"
HOMES = {"exudyn": "model", "matplotlib": "visuals", "meshio": "io"}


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
            "trackchain.postproc.run_summary, trackchain.jobs, trackchain.cli, "
            "trackchain.topology, trackchain.params; print('exudyn' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
