# SPDX-License-Identifier: Apache-2.0
"""Builds the extension xmpvo._xmpvo with the project's CMake (only Debian packages needed:
pybind11-dev, python3-dev, python3-numpy and the C++ build dependencies of .ci/install-deps).
XMPVO_BUILD_DIR=DIR reuses a configured build folder; CMAKE_ARGS adds options."""
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


def version():
    text = (ROOT / "CMakeLists.txt").read_text()
    return re.search(r"project\(xmpvo VERSION ([0-9.]+)", text).group(1)


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = Path(os.environ.get("XMPVO_BUILD_DIR") or Path(self.build_temp) / "cmake")
        build = build.resolve()
        args = ["-DCMAKE_BUILD_TYPE=Release", "-DXMPVO_BUILD_TESTS=OFF", "-DXMPVO_WITH_VTK=OFF",
                "-DXMPVO_WITH_PYTHON=ON", f"-DPython_EXECUTABLE={sys.executable}"]
        if shutil.which("ccache"):
            args.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
        args += shlex.split(os.environ.get("CMAKE_ARGS", ""))
        if not (build / "CMakeCache.txt").exists():
            subprocess.check_call(["cmake", "-S", str(ROOT), "-B", str(build)] + args)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 2))
        subprocess.check_call(["cmake", "--build", str(build), "--target", "_xmpvo", "-j", jobs])
        package = build / "python" / "xmpvo"
        built = next(package.glob("_xmpvo*.so"))
        target = Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(built, target)
        shutil.copy2(package / "libxmpvo_image_io.so", target.parent / "libxmpvo_image_io.so")


setup(version=version(), ext_modules=[Extension("xmpvo._xmpvo", sources=[])],
      cmdclass={"build_ext": CMakeBuild})
