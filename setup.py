"""Build of the compiled aerodynamics (``tailsitter.envs.physics._aero``): a MuJoCo engine plugin.

The plugin is plain C (``envs/physics/native/``) compiled against the headers that ship in the ``mujoco``
wheel and linked to that wheel's ``libmujoco.so.<version>``; the version is pinned in
``pyproject.toml`` (build and run time), because a plugin sees MuJoCo's structs directly.
It is loaded with ctypes (:mod:`tailsitter.envs.physics.native_aero`), not imported as a Python module.

The library finds ``libmujoco`` on its own (``ldd`` resolves it; loading it needs no ``import mujoco``
first) through its RUNPATH: ``$ORIGIN/../../../mujoco`` where a wheel installs it
(``site-packages/tailsitter/envs/physics/`` beside ``site-packages/mujoco/``) and, for a build in the
source tree (``pip install -e .``, ``make install``), the ``mujoco`` of the project's ``.venv``.
"""

import sys

from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

NATIVE = Path("envs") / "physics" / "native"


class BuildMujocoPlugin(build_ext):
    """build_ext with MuJoCo's include directory and library found from the installed wheel."""

    def build_extensions(self):
        import mujoco

        root = Path(mujoco.__file__).resolve().parent
        library = f"libmujoco.so.{mujoco.__version__}"
        if not (root / library).exists():
            raise RuntimeError(f"cannot build tailsitter's MuJoCo plugin: {root / library} not found (Linux only)")
        # installed: <site-packages>/tailsitter/envs/physics/_aero.so, <site-packages>/mujoco/libmujoco.so
        runpath = ["$ORIGIN/../../../mujoco"]
        if self.inplace or getattr(self, "editable_mode", False):
            # in the source tree: <repo>/envs/physics/_aero.so, the venv's mujoco (make install: <repo>/.venv)
            version = f"python{sys.version_info.major}.{sys.version_info.minor}"
            runpath.append(f"$ORIGIN/../../.venv/lib/{version}/site-packages/mujoco")
        for ext in self.extensions:
            ext.include_dirs.append(str(root / "include"))
            ext.library_dirs.append(str(root))
            ext.extra_link_args += [f"-l:{library}"] + [f"-Wl,-rpath,{path}" for path in runpath]
        super().build_extensions()

    def get_export_symbols(self, ext):
        return []  # a plugin library, not a Python module: no PyInit_ symbol to export


class BuildPy(build_py):
    """build_py without this file: the package's root is the repository's (``tailsitter`` = ``.``),
    and a wheel must not install ``tailsitter/setup.py``."""

    def find_package_modules(self, package, package_dir):
        return [m for m in super().find_package_modules(package, package_dir) if m[:2] != ("tailsitter", "setup")]


setup(
    ext_modules=[
        Extension(
            "tailsitter.envs.physics._aero",
            sources=[str(NATIVE / name) for name in ("aero_api.c", "aero_plugin.c", "plugin_registry.c",
                                                      "quiet_warnings.c")],
            depends=[str(NATIVE / name) for name in ("aero_model.h", "plugin_state.h", "plugin_registry.h")],
            include_dirs=[str(NATIVE)],
            # no -ffast-math (IEEE arithmetic: the same results in the plugin and the ctypes calls);
            # -fno-strict-aliasing: the plugin reads its parsed configuration in place
            extra_compile_args=["-std=c11", "-O2", "-Wall", "-Wextra", "-fno-strict-aliasing"],
            libraries=["m", "pthread"],
        )
    ],
    cmdclass={"build_ext": BuildMujocoPlugin, "build_py": BuildPy},
)
