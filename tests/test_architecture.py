"""The lines the architecture never crosses, checked on the sources' imports.

The layers, from the bottom: ``errors`` and ``_jit``; ``physics`` (the model's
equations); ``numerics`` (their discretisation); ``analysis`` (reading a
column deposit); ``config`` (its floor: base, files, floors, mixture, run,
units) and ``io``; ``geometries`` (one folder each, and the registry);
``config.api``, ``run`` and ``cli`` on top.  An arrow may only point down.
"""

import ast
import re
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "fipy_granular"
SOURCES = sorted(p for p in PKG.rglob("*.py") if "numba-" not in str(p))
GEOMETRIES = tuple(p.parent.name for p in sorted((PKG / "geometries").glob("*/geometry.py")))


def module_name(path):
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path):
    """The package's modules (dotted, absolute) and the outside packages a file imports,
    anywhere in it (lazy imports inside functions included)."""
    tree = ast.parse(path.read_text())
    pkg = module_name(path).split(".")
    if path.name != "__init__.py":
        pkg = pkg[:-1]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[: len(pkg) - (node.level - 1)]
                mod = ".".join(base + (node.module.split(".") if node.module else []))
            else:
                mod = node.module
            out.add(mod)
            for a in node.names:  # "from . import analysis" imports a module
                candidate = f"{mod}.{a.name}"
                rel = Path(*candidate.split("."))
                if (PKG.parent / rel).with_suffix(".py").exists() or (PKG.parent / rel).is_dir():
                    out.add(candidate)
    return out


def package_imports(path):
    return {m for m in imports(path) if m.startswith("fipy_granular")}


def in_layer(path, layer):
    return module_name(path).startswith(f"fipy_granular.{layer}")


def banned(names, prefixes):
    return sorted(n for n in names for p in prefixes if n == p or n.startswith(p + "."))


@pytest.mark.parametrize("path", [p for p in SOURCES if in_layer(p, "physics")],
                         ids=lambda p: p.name)
def test_physics_imports_only_the_lowest_floor(path):
    """The physics imports no FiPy, no I/O, no CLI and nothing of the package above it."""
    names = imports(path)
    assert not banned(names, ("fipy", "pyvista", "matplotlib", "argparse")), path
    for n in package_imports(path):
        assert n.startswith(("fipy_granular.physics", "fipy_granular.errors",
                             "fipy_granular._jit")), (path, n)


@pytest.mark.parametrize("path", [p for p in SOURCES if in_layer(p, "numerics")],
                         ids=lambda p: p.name)
def test_numerics_imports_no_geometry_config_run_or_io(path):
    """The numerics know the physics only, never a geometry (the run helpers of
    ``numerics.state`` reach the controller and the writers lazily, as the models do)."""
    for n in package_imports(path):
        assert n.startswith(("fipy_granular.numerics", "fipy_granular.physics",
                             "fipy_granular.errors", "fipy_granular._jit")) or \
            (path.name == "state.py" and n in ("fipy_granular.io.vtk",
                                               "fipy_granular.run.drive")), (path, n)


def test_deposit_and_surface_kernels_do_not_import_each_other():
    assert not any("deposit" in n for n in imports(PKG / "numerics" / "deposit.py")
                   if "kernel" in n or "rings" in n)
    for name in ("kernel.py", "rings.py", "fipy_flow.py", "fipy_rings.py"):
        assert not any("deposit" in n for n in imports(PKG / "numerics" / name)), name


def test_geometries_do_not_import_each_other():
    for path in SOURCES:
        mod = module_name(path)
        for g in GEOMETRIES:
            if mod.startswith(f"fipy_granular.geometries.{g}"):
                others = [f"fipy_granular.geometries.{o}" for o in GEOMETRIES if o != g]
                assert not banned(package_imports(path), others), path


@pytest.mark.parametrize("geo", GEOMETRIES)
def test_schemas_import_only_the_config_floor(geo):
    """A geometry's schema builds on the configs' floor (never on ``config.api``, which
    dispatches on the registry), the physics, the numerics' rules and its own geometry's
    modules (its model lazily, inside ``build``)."""
    path = PKG / "geometries" / geo / "schema.py"
    for n in package_imports(path):
        assert n.startswith(("fipy_granular.config.base", "fipy_granular.config.files",
                             "fipy_granular.config.floors", "fipy_granular.config.mixture",
                             "fipy_granular.config.run", "fipy_granular.config.flow",
                             "fipy_granular.errors",
                             "fipy_granular.physics", "fipy_granular.numerics.stepping",
                             "fipy_granular.numerics.state", "fipy_granular.numerics.rings",
                             f"fipy_granular.geometries.{geo}.")), (path, n)


def _geometry_literals(path):
    """String constants (not docstrings) naming a geometry or a key of one ("silo.nx")."""
    tree = ast.parse(path.read_text())
    docs = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)):
            body = getattr(node, "body", [])
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docs.add(id(body[0].value))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                and id(node) not in docs:
            for g in GEOMETRIES:
                if node.value == g or re.match(rf"{g}\.[a-z_]+$", node.value) \
                        or re.search(rf"\[{g}\]", node.value):
                    found.append(node.value)
    return found


def test_nothing_outside_geometries_names_a_geometry():
    """The job, the configs' dispatch, reports, sweeps and the CLI ask the registry: no code
    outside ``geometries/`` names a geometry or one of its keys (docstrings aside).  The
    public names of ``__init__`` are strings of module paths, not branches."""
    for path in SOURCES:
        mod = module_name(path)
        if mod.startswith("fipy_granular.geometries") or mod == "fipy_granular":
            continue
        assert not _geometry_literals(path), (path, _geometry_literals(path))
        geo_imports = [n for n in package_imports(path)
                       if n.startswith("fipy_granular.geometries.")
                       and n.split(".")[2] in GEOMETRIES]
        assert not geo_imports, (path, geo_imports)


def test_the_registry_is_one_line_per_geometry():
    """Every folder of ``geometries/`` with a ``geometry.py`` is registered, and nothing else."""
    from fipy_granular.geometries import GEOMETRIES as registered
    folders = sorted(p.parent.name for p in (PKG / "geometries").glob("*/geometry.py"))
    assert sorted(registered) == folders


def test_no_import_cycle():
    """The import graph of the package's modules (lazy imports included) has no cycle."""
    graph = {module_name(p): {n for n in package_imports(p)} for p in SOURCES}
    modules = set(graph)
    # a package import ("fipy_granular.config") stands for its __init__ only
    graph = {m: {n for n in deps if n in modules and n != m} for m, deps in graph.items()}
    state = {}

    def visit(m, stack):
        state[m] = "open"
        for n in graph[m]:
            if state.get(n) == "open":
                cycle = stack[stack.index(n):] + [n]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if n not in state:
                visit(n, stack + [n])
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])


def test_no_module_over_500_lines():
    long = [(module_name(p), n) for p in SOURCES
            if (n := len(p.read_text().splitlines())) > 500]
    assert not long, long


def test_only_the_cli_reads_the_command_line():
    for path in SOURCES:
        if path.name in ("cli.py", "__main__.py"):
            continue
        assert "sys.argv" not in path.read_text(), path


def test_errors_are_the_lowest_floor():
    """errors.py imports nothing of the package, so every room may use it."""
    assert not package_imports(PKG / "errors.py")


def test_the_controller_knows_no_model():
    """The one owner of time drives any model: it imports none of them, nor any writer
    (only the errors of the lowest floor)."""
    names = package_imports(PKG / "run" / "controller.py")
    assert names <= {"fipy_granular.errors"}, names


def test_every_reference_to_the_model_document_exists():
    """The repository stands alone: docs/model.md exists, and every 'docs/model.md, section
    N.M' cited in the sources, tests and README names a heading it has; no file cites the
    project's outside notes (a file named in capitals, MODEL dot md), which a user of the
    clone does not have."""
    root = PKG.parent
    doc = (root / "docs" / "model.md").read_text()
    headings = set(re.findall(r"^#+ (\d+(?:\.\d+)*)[. ]", doc, flags=re.M))
    files = [root / "README.md", *SOURCES, *(root / "tests").glob("*.py"),
             *(root / "examples").glob("*.py")]
    for path in files:
        text = path.read_text()
        assert ("MODEL" + ".md") not in text, path
        for cited in re.findall(r"docs/model\.md,? sections? (\d+(?:\.\d+)*)", text):
            assert cited in headings, (path, cited)


def test_the_documents_name_files_that_exist():
    """Every ``path.py`` that docs/model.md and the README name (in backticks) is a file of
    the repository (the package's are named relative to ``fipy_granular/``)."""
    root = PKG.parent
    for doc in ("docs/model.md", "README.md"):
        for name in set(re.findall(r"`([A-Za-z_/]+\.py)`", (root / doc).read_text())):
            assert (PKG / name).exists() or (root / name).exists(), (doc, name)


def test_no_compiled_kernel_holds_a_parallel_loop():
    """numba loads a cached kernel that holds a parallel loop into a process whose threads it
    has not started by a segmentation fault (the cylinder's cached loop and ``--dry-run``,
    reproduced; README, "One core"): the package's kernels stay serial."""
    for path in PKG.rglob("*.py"):
        text = path.read_text()
        assert "parallel=True" not in text and "prange" not in text, path
