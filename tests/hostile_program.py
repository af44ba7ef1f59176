"""A hostile external program for the ``command`` solver: ``hostile_program.py MODE TOUR [INFO]``.

The tour it writes, where it writes one, is ``1 2 3``: the instance is three singleton clusters.

* ``escape``, ``escape-hang``: write the tour, then double-fork a grandchild that moves to a
  session of its own, ignores SIGTERM, keeps stdout and stderr open, burns 0.3 s of CPU, writes
  ``PID FOLDER`` to INFO (FOLDER: the tour's) and sleeps; once INFO is there, exit (``escape``)
  or sleep until killed (``escape-hang``).
* ``symlink``, ``fifo``, ``directory``, ``big``: the tour path is a symbolic link to /dev/zero, a
  FIFO, a folder, or a 2 MiB file.
* ``stderr``: 1 MiB of stderr on one line, then exit status 1.
"""

import os
import signal
import sys
import time


def _grandchild(info: str, folder: str) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    start = time.process_time()
    while time.process_time() - start < 0.3:
        pass
    with open(info + ".part", "w") as fh:
        fh.write(f"{os.getpid()} {folder}")
    os.rename(info + ".part", info)
    time.sleep(600)


def _escape(tour: str, info: str, hang: bool) -> None:
    with open(tour, "w") as fh:
        fh.write("1\n2\n3\n")
    if os.fork() == 0:
        os.setsid()
        if os.fork() == 0:
            _grandchild(info, os.path.dirname(os.path.abspath(tour)))
        os._exit(0)
    os.wait()
    while not os.path.exists(info):
        time.sleep(0.01)
    if hang:
        time.sleep(600)


def main(mode: str, tour: str, info: str = "") -> None:
    if mode in ("escape", "escape-hang"):
        _escape(tour, info, mode == "escape-hang")
    elif mode == "symlink":
        os.symlink("/dev/zero", tour)
    elif mode == "fifo":
        os.mkfifo(tour)
    elif mode == "directory":
        os.mkdir(tour)
    elif mode == "big":
        with open(tour, "w") as fh:
            fh.write("1\n2\n3\n" + " " * (2 << 20))
    elif mode == "stderr":
        sys.stderr.write("x" * (1 << 20) + "\n")
        sys.exit(1)
    else:
        sys.exit(f"unknown mode {mode!r}")


if __name__ == "__main__":
    main(*sys.argv[1:])
