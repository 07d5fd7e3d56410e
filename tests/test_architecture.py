"""The lines the architecture never crosses, checked on the sources' imports."""

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "fipy_granular"


def imports(path):
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = "." * node.level + (node.module or "")
            out.add(base)
            out |= {f"{base}.{a.name}" if base.endswith(".") is False else base + a.name
                    for a in node.names}
    return out


@pytest.mark.parametrize("module", ["mixture.py", "steady.py", "presets.py",
                                    "steady_cylindrical.py", "errors.py", "controller.py"])
def test_physics_imports_no_fipy_io_or_cli(module):
    names = imports(PKG / module)
    for banned in ("fipy", "pyvista", "matplotlib", ".io", ".cli", ".job", ".silo", "argparse"):
        assert not any(n == banned or n.startswith(banned + ".") for n in names), (module, banned)


def test_deposit_and_surface_do_not_import_each_other():
    assert not any("surface" in n for n in imports(PKG / "deposit.py"))
    for path in (PKG / "surface").glob("*.py"):
        assert not any("deposit" in n for n in imports(path)), path


def test_only_the_cli_reads_the_command_line():
    for path in PKG.rglob("*.py"):
        if path.name in ("cli.py", "__main__.py"):
            continue
        assert "sys.argv" not in path.read_text(), path


def test_errors_are_the_lowest_floor():
    """errors.py imports nothing of the package, so every room may use it."""
    assert not any(n.startswith(".") for n in imports(PKG / "errors.py"))


def test_the_controller_knows_no_model():
    """The one owner of time drives any model: it imports none of them, nor any writer
    (only the errors of the lowest floor)."""
    names = imports(PKG / "controller.py")
    assert all(n.startswith(".errors") for n in names if n.startswith(".")), names


def test_every_reference_to_the_model_document_exists():
    """The repository stands alone: docs/model.md exists, and every 'docs/model.md, section
    N.M' cited in the sources, tests and README names a heading it has; no file cites the
    project's outside notes (a file named in capitals, MODEL dot md), which a user of the
    clone does not have."""
    import re
    root = PKG.parent
    doc = (root / "docs" / "model.md").read_text()
    headings = set(re.findall(r"^#+ (\d+(?:\.\d+)*)[. ]", doc, flags=re.M))
    files = [root / "README.md", *PKG.rglob("*.py"), *(root / "tests").glob("*.py"),
             *(root / "examples").glob("*.py")]
    for path in files:
        text = path.read_text()
        assert ("MODEL" + ".md") not in text, path
        for cited in re.findall(r"docs/model\.md,? sections? (\d+(?:\.\d+)*)", text):
            assert cited in headings, (path, cited)
