"""Build of the compiled aerodynamics (``tailsitter.envs.physics._aero``): a MuJoCo engine plugin.

The plugin is plain C (``envs/physics/native/``) compiled against the headers that ship in the ``mujoco``
wheel and linked to that wheel's ``libmujoco.so.<version>``; the version is pinned in
``pyproject.toml`` (build and run time), because a plugin sees MuJoCo's structs directly.
It is loaded with ctypes (:mod:`tailsitter.envs.physics.native_aero`), not imported as a Python module.
"""

from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

NATIVE = Path("envs") / "physics" / "native"


class BuildMujocoPlugin(build_ext):
    """build_ext with MuJoCo's include directory and library found from the installed wheel."""

    def build_extensions(self):
        import mujoco

        root = Path(mujoco.__file__).resolve().parent
        library = f"libmujoco.so.{mujoco.__version__}"
        if not (root / library).exists():
            raise RuntimeError(f"cannot build tailsitter's MuJoCo plugin: {root / library} not found (Linux only)")
        for ext in self.extensions:
            ext.include_dirs.append(str(root / "include"))
            ext.library_dirs.append(str(root))
            # the wheel's libmujoco sits next to tailsitter in site-packages: mujoco/ beside tailsitter/
            ext.extra_link_args += [f"-l:{library}", "-Wl,-rpath,$ORIGIN/../../mujoco"]
        super().build_extensions()

    def get_export_symbols(self, ext):
        return []  # a plugin library, not a Python module: no PyInit_ symbol to export


setup(
    ext_modules=[
        Extension(
            "tailsitter.envs.physics._aero",
            sources=[str(NATIVE / "aero_api.c"), str(NATIVE / "aero_plugin.c")],
            depends=[str(NATIVE / "aero_model.h"), str(NATIVE / "plugin_state.h")],
            include_dirs=[str(NATIVE)],
            # no -ffast-math (IEEE arithmetic: the same results in the plugin and the ctypes calls);
            # -fno-strict-aliasing: the plugin reads its parsed configuration in place
            extra_compile_args=["-std=c11", "-O2", "-Wall", "-Wextra", "-fno-strict-aliasing"],
            libraries=["m"],
        )
    ],
    cmdclass={"build_ext": BuildMujocoPlugin},
)
