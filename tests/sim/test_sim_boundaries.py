"""sim stands alone: it never imports fcu, groundstation or tools."""

import ast
from pathlib import Path

import sim

FORBIDDEN = {"fcu", "groundstation", "tools"}


def test_sim_imports_nothing_of_the_other_programs():
    root = Path(sim.__file__).parent
    files = sorted(root.rglob("*.py"))
    assert len(files) > 10
    for f in files:
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module or ""]
            else:
                continue
            for n in names:
                assert n.split(".")[0] not in FORBIDDEN, f"{f.relative_to(root.parent)} imports {n}"
