"""Build of rotcli's optional C kernel (rotcli.io._kernel, sources in rotcli/io/csrc/);
everything else is in pyproject.toml.

The kernel is built with the system C compiler when there is one.  If it cannot
be built (no compiler, no Python headers), the install still succeeds and the
numpy engine serves: ``rotcli --version`` says which engine is in use.
Flags: -O2 and -ffp-contract=off (no fused multiply-add: every engine must
round the same operations the same way).
"""

import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.errors import CCompilerError, CompileError, ExecError, PlatformError

_FAILED = (CCompilerError, CompileError, ExecError, PlatformError, OSError)


class OptionalBuildExt(build_ext):
    """build_ext that warns instead of failing: the kernel is an accelerator."""

    def run(self):
        try:
            super().run()
        except _FAILED as err:
            self._skip(err)

    def build_extension(self, ext):
        try:
            super().build_extension(ext)
        except _FAILED as err:
            self._skip(err)

    @staticmethod
    def _skip(err):
        print(f"warning: rotcli's C kernel was not built ({err}); the numpy engine will serve",
              file=sys.stderr)


FLAGS = [] if sys.platform == "win32" else ["-O2", "-ffp-contract=off", "-fno-fast-math",
                                            "-std=gnu11"]

SOURCES = [f"rotcli/io/csrc/{name}.c" for name in ("module", "tables", "twostep", "affine")]
HEADERS = [f"rotcli/io/csrc/{name}.h" for name in ("numtext", "numparse", "numformat", "fields",
                                                  "kernel")]

setup(
    ext_modules=[Extension("rotcli.io._kernel", SOURCES, depends=HEADERS,
                           extra_compile_args=FLAGS, optional=True)],
    cmdclass={"build_ext": OptionalBuildExt},
)
