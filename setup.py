"""setuptools driving the project's CMake: builds the pybind11 module cavg._core (target
cavg_python) and installs it with the pure-Python part of the package (python/cavg). No download
at build time: CMake finds the Debian packages the project builds with (tools/setup.sh).

Build directory: build/pip-<python tag> in the source tree (CAVG_PIP_BUILD_DIR overrides);
ccache is used when installed; CAVG_CMAKE_ARGS adds CMake arguments; CAVG_PIP_JOBS sets the
parallel jobs (default: the CPUs)."""

import glob
import os
import shlex
import shutil
import subprocess
import sys
import sysconfig

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        tag = sysconfig.get_config_var("SOABI") or f"py{sys.version_info[0]}{sys.version_info[1]}"
        build_dir = (os.environ.get("CAVG_PIP_BUILD_DIR")
                     or os.path.join(ROOT, "build", f"pip-{tag}"))
        args = ["cmake", "-S", ROOT, "-B", build_dir, "-DCMAKE_BUILD_TYPE=Release",
                "-DCAVG_PYTHON_MODULE=ON", "-DCAVG_BUILD_TESTS=OFF",
                f"-DPython3_EXECUTABLE={sys.executable}"]
        if not os.path.exists(os.path.join(build_dir, "CMakeCache.txt")) and shutil.which("ninja"):
            args += ["-G", "Ninja"]
        if shutil.which("ccache"):
            args += ["-DCMAKE_CXX_COMPILER_LAUNCHER=ccache", "-DCMAKE_C_COMPILER_LAUNCHER=ccache"]
        args += shlex.split(os.environ.get("CAVG_CMAKE_ARGS", ""))
        subprocess.check_call(args)
        jobs = os.environ.get("CAVG_PIP_JOBS") or str(os.cpu_count() or 1)
        subprocess.check_call(["cmake", "--build", build_dir, "--target", "cavg_python",
                               "-j", jobs])
        built = glob.glob(os.path.join(build_dir, "python", "cavg", "_core*.so"))
        if len(built) != 1:
            raise RuntimeError(f"cavg: expected one built module _core*.so in {build_dir}, "
                               f"found {built}")
        dest = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(dest), exist_ok=True)
        shutil.copyfile(built[0], dest)


setup(
    name="cavg",
    version="0.1.0",
    description="Multi-agent graph RL for connected automated vehicles on SUMO: the env "
                "(libsumo) and trained policies from Python",
    python_requires=">=3.9",
    install_requires=["numpy"],
    packages=["cavg"],
    package_dir={"cavg": "python/cavg"},
    ext_modules=[Extension("cavg._core", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": os.path.join("build", "setuptools")},
             "egg_info": {"egg_base": os.path.join("build")}},
    zip_safe=False,
)
