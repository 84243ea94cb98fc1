"""Build the two small C extensions; everything else is in pyproject.toml.

Both are optional: when a compiler is missing the package installs without them and the same
computations run in numpy (identical results, slower).
``synthesis/abstraction/_kernels.c`` holds the abstraction's inner loops,
``synthesis/examples/_scots_vehicle.c`` the SCOTS vehicle's right-hand side; both include the
shared ``synthesis/_buffers.h``. ``-ffp-contract=off`` keeps every
multiply and add separately rounded, as numpy does, so the two paths agree bit for bit.
"""

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

FLAGS = ["-O3", "-ffp-contract=off", "-fno-fast-math"]


class OptionalBuildExt(build_ext):
    """Build extensions when possible; warn instead of failing the install."""

    def run(self) -> None:
        try:
            super().run()
        except Exception as err:  # noqa: BLE001 - any compiler failure
            print(f"warning: C extensions not built ({err}); using the numpy code paths")

    def build_extension(self, ext: Extension) -> None:
        try:
            super().build_extension(ext)
        except Exception as err:  # noqa: BLE001
            print(f"warning: {ext.name} not built ({err}); using the numpy code path")


setup(
    ext_modules=[
        Extension(
            "synthesis.abstraction._kernels",
            ["synthesis/abstraction/_kernels.c"],
            include_dirs=["synthesis"],
            depends=["synthesis/_buffers.h"],
            extra_compile_args=FLAGS,
        ),
        Extension(
            "synthesis.examples._scots_vehicle",
            ["synthesis/examples/_scots_vehicle.c"],
            include_dirs=["synthesis"],
            depends=["synthesis/_buffers.h"],
            extra_compile_args=FLAGS,
        ),
    ],
    cmdclass={"build_ext": OptionalBuildExt},
)
