"""The architecture's import contracts: processes couple only through MAVLink.

sim never imports fcu, groundstation or tools; fcu never imports sim, groundstation
or tools; groundstation imports neither fcu, sim nor tools; iolib (the I/O library all
three programs use, like pymavlink) imports none of them. Checked on the source
(every import statement, including ones inside functions), so a violation fails
here even if no test happens to execute it.
"""

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
FORBIDDEN = {
    "sim": {"fcu", "groundstation", "tools"},
    "fcu": {"sim", "groundstation", "tools"},
    "groundstation": {"fcu", "sim", "tools"},
    "iolib": {"fcu", "sim", "groundstation", "tools"},
}


def imported_top_levels(path: pathlib.Path, package: str) -> set[tuple[str, int]]:
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                out.add((alias.name.split(".")[0], node.lineno))
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0 and node.module:
                out.add((node.module.split(".")[0], node.lineno))
            elif node.level > 0:
                # A relative import stays inside its package unless it climbs out of it.
                depth = len(path.relative_to(ROOT / package).parts) - 1
                if node.level > depth + 1:
                    out.add(("<outside " + package + ">", node.lineno))
    return out


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_respects_import_contract(package):
    violations = []
    files = sorted((ROOT / package).rglob("*.py"))
    assert files, f"no sources found for {package}"
    for path in files:
        for top, line in imported_top_levels(path, package):
            if top in FORBIDDEN[package] or top.startswith("<outside"):
                violations.append(f"{path.relative_to(ROOT)}:{line} imports {top}")
    assert not violations, "processes must couple only through MAVLink:\n" + "\n".join(violations)


def test_contract_checker_catches_a_violation(tmp_path):
    """The checker itself can fail: a planted `import fcu` inside sim is found."""
    bad = ROOT / "sim" / "_planted_violation.py"
    bad.write_text("def f():\n    from fcu.core import Firmware\n")
    try:
        assert ("fcu", 2) in imported_top_levels(bad, "sim")
        with pytest.raises(AssertionError, match="imports fcu"):
            test_package_respects_import_contract("sim")
    finally:
        bad.unlink()
