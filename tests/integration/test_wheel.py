"""The built wheel carries every module and table (the coefficient tables as package data)."""


from repo import ROOT

PAPER_LAMBDAS = tuple(round(0.05 * k, 2) for k in range(1, 20))


def test_the_wheel_carries_every_module_and_table(tmp_path):
    """What `pip install .` installs (a wheel built from this tree) holds every module of the
    three packages and every shipped table: checked on the wheel itself, so it holds under
    an editable install (`pip install -e .`) too."""
    import shutil
    import subprocess
    import sys
    import zipfile

    root = ROOT
    # Built from a clean copy: setuptools reuses a build/ folder it finds in the tree, which would hide a module
    # the package list misses.
    source = tmp_path / "source"
    shutil.copytree(root, source, ignore=shutil.ignore_patterns(".git", ".venv", "build", "*.egg-info", "runs",
                                                                "__pycache__", ".pytest_cache", ".benchmarks"))
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--wheel-dir",
                           str(tmp_path / "wheel"), str(source)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    (wheel,) = (tmp_path / "wheel").glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {path.relative_to(root).as_posix() for package in ("firmware_py", "sim_bridge", "coeffs")
                for path in (root / package).rglob("*") if path.suffix in (".py", ".yaml") and "__pycache__" not in path.parts}
    assert expected and expected <= names, sorted(expected - names)
