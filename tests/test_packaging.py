"""The wheel installs one top-level package, `fcuemu`, holding every module and data file of the tree."""

import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
FOLDERS = ("fcu", "sim", "groundstation", "tools", "iolib")
DATA = (".toml", ".md", ".onnx", ".json")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> pathlib.Path:
    """Built from a copy of the tree: a build leaves a build/ folder behind, and an old one would leak
    modules that no longer exist into the next wheel."""
    src = tmp_path_factory.mktemp("src") / "fcuemu"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".git", ".venv", "build", "dist", "*.egg-info",
                                                             "__pycache__", ".pytest_cache"))
    out = tmp_path_factory.mktemp("wheel")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(src)],
                       capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stderr[-2000:]
    (path,) = out.glob("fcuemu-*.whl")
    return path


def _tree_files() -> set[str]:
    files = set()
    for folder in FOLDERS:
        for p in (ROOT / folder).rglob("*"):
            if p.is_file() and "__pycache__" not in p.parts and p.suffix in (".py", *DATA):
                files.add("fcuemu/" + p.relative_to(ROOT).as_posix())
    return files


def test_wheel_holds_exactly_one_top_level_package(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names}
    assert tops == {"fcuemu", wheel.name.split("-py")[0] + ".dist-info"}, tops
    meta = wheel.name.split("-py")[0] + ".dist-info"
    assert zipfile.ZipFile(wheel).read(f"{meta}/top_level.txt").decode().split() == ["fcuemu"]


def test_wheel_holds_every_module_and_data_file_and_nothing_else(wheel):
    names = {n for n in zipfile.ZipFile(wheel).namelist() if not n.startswith(wheel.name.split("-py")[0])}
    missing = sorted(_tree_files() - names)
    assert not missing, "left out of the wheel (add the package to pyproject.toml):\n" + "\n".join(missing)
    extra = sorted(names - _tree_files())
    assert not extra, "in the wheel but not in the tree:\n" + "\n".join(extra)


def test_wheel_commands_point_into_fcuemu(wheel):
    z = zipfile.ZipFile(wheel)
    meta = wheel.name.split("-py")[0] + ".dist-info"
    entry = z.read(f"{meta}/entry_points.txt").decode()
    assert "fcuemu = fcuemu.tools.cli:main" in entry
    assert "gcs = fcuemu.groundstation.cli:main" in entry


def test_unpacked_wheel_runs_on_its_own(wheel, tmp_path):
    """From the unpacked wheel alone (this checkout's editable hook removed), the entry points import and run."""
    zipfile.ZipFile(wheel).extractall(tmp_path / "site")
    boot = ("import sys\n"
            "sys.meta_path[:] = [f for f in sys.meta_path if 'editable' not in getattr(f, '__module__', '')]\n"
            "sys.path_hooks[:] = [h for h in sys.path_hooks if 'editable' not in getattr(h, '__module__', '')]\n"
            "sys.path_importer_cache.clear()\n"
            f"sys.path.insert(0, {str(tmp_path / 'site')!r})\n"
            "import runpy\n"
            "sys.argv = [sys.argv[1]] + sys.argv[2:]\n"
            "runpy.run_module(sys.argv[0], run_name='__main__', alter_sys=True)\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    for module, expect in (("fcuemu.tools.cli", "sitl"), ("fcuemu.fcu", "--instance"), ("fcuemu.sim", "--airframe"),
                           ("fcuemu.groundstation", "status")):
        r = subprocess.run([sys.executable, "-c", boot, module, "--help"], capture_output=True, text=True,
                           cwd=tmp_path, env=env, timeout=60)
        assert r.returncode == 0, (module, r.stderr[-1500:])
        assert expect in r.stdout, (module, r.stdout[-500:])
    where = subprocess.run([sys.executable, "-c", boot.replace("import runpy", "import fcuemu.sim.airframe as a; "
                                                                               "print(a.__file__); raise SystemExit"),
                            "x"], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=60)
    assert where.stdout.strip().startswith(str(tmp_path / "site")), where.stdout + where.stderr
