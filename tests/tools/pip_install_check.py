#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The README's pip install, end to end (ctest python_pip_install):

  1. a copy of the source tree (what a clean clone holds, no build folders),
  2. a venv with --system-site-packages (Debian marks its python externally managed; the
     venv sees python3-numpy and python3-setuptools),
  3. `pip install --no-build-isolation --no-index .` in the copy (XMPVO_BUILD_DIR = this
     build folder, so the CMake build is reused instead of repeated),
  4. the README's Python example, run with the venv's python from an empty folder outside
     the source tree, with no PYTHONPATH and no xmpvo on PATH.

Exit 77 (skipped) when venv or pip is missing or SPX is not beside the checkout.
usage: pip_install_check.py SOURCE_DIR BUILD_DIR"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

SKIP = 77


def skip(why):
    print(f"SKIPPED: {why}")
    sys.exit(SKIP)


def run(cmd, **kw):
    print("+", " ".join(str(c) for c in cmd), flush=True)
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, **kw)
    print(r.stdout)
    if r.returncode != 0:
        sys.exit(f"FAILED ({r.returncode}): {' '.join(str(c) for c in cmd)}")
    return r.stdout


def readme_example(readme):
    """The ```python block of the README's Python section that renders SPX."""
    section = readme.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    for block in re.findall(r"```python\n(.*?)```", section, re.S):
        if "spx" in block.lower():
            return block
    sys.exit("README.md: no Python example rendering SPX in the section 'Python'")


def main():
    source, build = Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve()
    spx = source.parent / "shared" / "meshes" / "spx.vtk"
    if not spx.exists():
        skip(f"{spx} is missing")
    python = "/usr/bin/python3" if Path("/usr/bin/python3").exists() else sys.executable
    probe = subprocess.run([python, "-c", "import venv, ensurepip"], capture_output=True)
    if probe.returncode != 0:
        skip(f"{python} has no venv/ensurepip (Debian: apt-get install python3-venv)")

    tmp = Path(tempfile.mkdtemp(prefix="xmpvo_pip_"))
    try:
        tree = tmp / "xmpvo"
        ignore = shutil.ignore_patterns(".git", "build", "build-*", "out", "__pycache__",
                                        "*.egg-info")
        shutil.copytree(source, tree, ignore=ignore)
        venv = tmp / "venv"
        run([python, "-m", "venv", "--system-site-packages", venv])
        vpy = venv / "bin" / "python"
        if subprocess.run([vpy, "-m", "pip", "--version"], capture_output=True).returncode != 0:
            skip("the venv has no pip (Debian: apt-get install python3-pip python3-venv)")
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
        env["XMPVO_BUILD_DIR"] = str(build)
        env["PIP_NO_INPUT"] = "1"
        run([vpy, "-m", "pip", "install", "--no-build-isolation", "--no-index", "."],
            cwd=tree, env=env)

        # The example, outside the source tree and without the build folder or the CLI.
        work = tmp / "example"
        work.mkdir()
        example = readme_example((source / "README.md").read_text())
        example = example.replace("../shared/meshes/spx.vtk", str(spx))
        (work / "example.py").write_text(example)
        env.pop("XMPVO_BUILD_DIR")
        env["PATH"] = os.pathsep.join(
            p for p in env.get("PATH", "").split(os.pathsep)
            if p and not Path(p, "xmpvo").exists())
        out = run([vpy, "-I", "example.py"], cwd=work, env=env)
        where = run([vpy, "-I", "-c", "import xmpvo; print(xmpvo.__file__)"], cwd=work, env=env)
        if not Path(where.strip()).resolve().is_relative_to(venv.resolve()):
            sys.exit(f"xmpvo was imported from {where.strip()}, not from the venv {venv}")
        # The image IO module the installed package loads is its own (beside _xmpvo), not
        # the build folder's.
        maps = run([vpy, "-I", "-c",
                    "import numpy, xmpvo; xmpvo.write_png('probe.png', numpy.zeros((2, 2, 4), "
                    "'float32')); print(*sorted({l.split()[-1] for l in open('/proc/self/maps') "
                    "if 'libxmpvo_image_io' in l}))"], cwd=work, env=env).split()
        if not maps or not all(Path(m).resolve().is_relative_to(venv.resolve()) for m in maps):
            sys.exit(f"the installed package loaded the image IO module from {maps}, not the venv")
        if "'violating_rays': 0" not in out:
            sys.exit("the example's audit did not print 'violating_rays': 0")
        for name in ("spx.png", "spx.exr"):
            if not (work / name).exists() or (work / name).stat().st_size == 0:
                sys.exit(f"the example wrote no {name}")
        print("pip install and the README's Python example: ok")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
