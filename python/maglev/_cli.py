"""The `maglev` command a wheel installs: the CLI binary built with the wheel
(``maglev/bin/maglev``, beside its FMU libraries), run with the arguments
given. The same program as ``target/release/maglev`` and the archives' one,
not a re-implementation."""

import os
import stat
import sys


def binary():
    """The path of the bundled ``maglev`` binary, or None (an editable build
    by ``maturin develop`` has none: ``bash scripts/dist`` builds the wheel
    that carries it)."""
    here = os.path.dirname(os.path.abspath(__file__))
    exe = os.path.join(here, "bin", "maglev.exe" if os.name == "nt" else "maglev")
    return exe if os.path.isfile(exe) else None


def main():
    exe = binary()
    if exe is None:
        sys.stderr.write(
            "maglev: this installation of the Python package carries no `maglev` binary "
            "(an editable build); the wheel that `bash scripts/dist` writes carries it, "
            "and a checkout has target/release/maglev\n"
        )
        return 2
    if not os.access(exe, os.X_OK):
        # an installer that dropped the executable bit
        os.chmod(exe, os.stat(exe).st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    if os.name == "nt":
        import subprocess

        return subprocess.call([exe, *sys.argv[1:]])
    os.execv(exe, [exe, *sys.argv[1:]])


if __name__ == "__main__":
    sys.exit(main())
