"""The architecture's import contracts, checked on the source of every module.

- Processes couple only through MAVLink: sim never imports fcu, groundstation or tools; fcu
  never imports sim, groundstation or tools; groundstation imports neither fcu, sim nor tools;
  iolib (the I/O library all three programs use, like pymavlink) imports none of them.
- Everything is imported through its one installed name (`fcuemu.fcu...`), never as a bare
  top-level `fcu` / `sim` / ...: run from the repository root both would resolve, and the same
  module would be loaded twice.
- No import circles between modules.

Every import statement counts, including ones inside functions, so a violation fails here even
if no test happens to execute it.
"""

import ast
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ("fcu", "sim", "groundstation", "tools", "iolib")
FORBIDDEN = {
    "sim": {"fcu", "groundstation", "tools"},
    "fcu": {"sim", "groundstation", "tools"},
    "groundstation": {"fcu", "sim", "tools"},
    "iolib": {"fcu", "sim", "groundstation", "tools"},
}


def module_name(root: pathlib.Path, path: pathlib.Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(["fcuemu", *parts])


def imports_of(root: pathlib.Path, path: pathlib.Path) -> list[tuple[str, int]]:
    """(absolute module name, line) of every import in `path`; relative imports resolved."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    package = module_name(root, path).split(".")
    if path.name != "__init__.py":
        package.pop()
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                base = node.module or ""
            else:
                base = ".".join(package[:len(package) - node.level + 1] + ([node.module] if node.module else []))
            # `from pkg import sub` imports the submodule pkg.sub when there is one.
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                out.append((sub if _exists(root, sub) else base, node.lineno))
    return out


def _exists(root: pathlib.Path, module: str) -> bool:
    parts = module.split(".")
    if parts[0] != "fcuemu" or len(parts) < 2:
        return False
    p = root.joinpath(*parts[1:])
    return p.with_suffix(".py").is_file() or (p / "__init__.py").is_file()


def sources(root: pathlib.Path, package: str) -> list[pathlib.Path]:
    return sorted(p for p in (root / package).rglob("*.py") if "__pycache__" not in p.parts)


def contract_violations(root: pathlib.Path, package: str) -> list[str]:
    out = []
    for path in sources(root, package):
        for name, line in imports_of(root, path):
            parts = name.split(".")
            if parts[0] == "fcuemu" and len(parts) > 1 and parts[1] in FORBIDDEN[package]:
                out.append(f"{path.relative_to(root)}:{line} imports {name}")
    return out


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_respects_import_contract(package):
    assert sources(ROOT, package), f"no sources found for {package}"
    violations = contract_violations(ROOT, package)
    assert not violations, "processes must couple only through MAVLink:\n" + "\n".join(violations)


def test_contract_checker_catches_a_violation(tmp_path):
    """The checker itself can fail: a planted `from fcuemu.fcu...` inside a copy of sim is found."""
    shutil.copytree(ROOT / "sim", tmp_path / "sim", ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "sim" / "planted.py").write_text("def f():\n    from fcuemu.fcu.core import Firmware\n")
    (tmp_path / "sim" / "planted_relative.py").write_text("from ..tools import cli\n")
    found = contract_violations(tmp_path, "sim")
    assert found == ["sim/planted.py:2 imports fcuemu.fcu.core", "sim/planted_relative.py:1 imports fcuemu.tools"]


def test_nothing_is_imported_under_a_bare_top_level_name():
    tops = set(PACKAGES)
    bad = []
    for folder in (*PACKAGES, "tests", "examples"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
                names = []
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                bad += [f"{path.relative_to(ROOT)}:{node.lineno} imports {n}" for n in names if n.split(".")[0] in tops]
    assert not bad, "import through fcuemu.*:\n" + "\n".join(bad)


def import_graph(root: pathlib.Path) -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for package in PACKAGES:
        for path in sources(root, package):
            me = module_name(root, path)
            graph.setdefault(me, set()).update(n for n, _ in imports_of(root, path)
                                               if n.startswith("fcuemu.") and n != me and _exists(root, n))
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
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
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_circles():
    found = circles(import_graph(ROOT))
    assert not found, "import circles:\n" + "\n".join(" <-> ".join(c) for c in found)


def test_circle_finder_finds_a_planted_circle():
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_firmware_process_starts_without_numpy_or_pyserial():
    """Start-up is the first heartbeat (goal 0.3 s): numpy alone costs ~0.1 s to import, so the fcu
    loads it only for what needs it (a magnetometer fit), and pyserial only for a serial link."""
    import subprocess
    import sys

    code = "import sys, fcuemu.fcu.process; print(sorted(m for m in ('numpy', 'serial', 'scipy') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True).stdout
    assert out.strip() == "[]"


def test_sitl_checks_its_arguments_without_the_firmware_or_the_plant():
    """`fcuemu sitl` prestarts the fcu while it checks its arguments (tools/launcher.py `prestart`); the
    checks and the airframe defaults load the parameter table and the airframe file only, not the
    firmware's topics, the plant, numpy or the MAVLink dialect (a signing key would load the last)."""
    import subprocess
    import sys

    code = ("import sys, tempfile; from fcuemu.tools import sitl, vehicle_spec; from fcuemu.tools.preflight import "
            "check_spec; spec = vehicle_spec.VehicleSpec(); check_spec(spec); "
            "vehicle_spec.fcu_defaults_file(spec, tempfile.mkdtemp()); print(sorted(m for m in ('fcuemu.fcu.topics', "
            "'fcuemu.sim.plant', 'numpy', 'pymavlink.dialects.v20.common') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True).stdout
    assert out.strip() == "[]"
