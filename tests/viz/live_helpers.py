"""What the live-view tests share: a small robot's model file and recorded stream, and `track` run as a subprocess."""

import os
import queue
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np

import lateralline

SRC = Path(lateralline.__file__).resolve().parents[1]


def csv_lines(times, pressures):
    """The stream `track` reads: a header, then ``t, p1, ..., pN`` per sample (empty field: missing)."""
    n = pressures.shape[1]
    head = "t, " + ", ".join(f"p{k + 1}" for k in range(n))
    rows = [",".join([repr(float(t))] + ["" if np.isnan(x) else repr(float(x)) for x in p]) for t, p in zip(times, pressures)]
    return [head] + rows


class Track:
    """``lateralline track`` in a subprocess, fed through a pipe so that the test paces the stream.

    Standard output (the JSON lines) and standard error are read by threads
    into queues; every wait has a generous deadline so that a broken build
    fails instead of hanging (no assertion is on a duration).
    """

    def __init__(self, *args):
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONPATH=f"{SRC}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
        self.proc = subprocess.Popen([sys.executable, "-c", "from lateralline.cli import main; main()", "track", *map(str, args)],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        self.out, self.err = queue.Queue(), queue.Queue()
        self.err_lines = []
        for stream, q in ((self.proc.stdout, self.out), (self.proc.stderr, self.err)):
            threading.Thread(target=self._pump, args=(stream, q), daemon=True).start()

    @staticmethod
    def _pump(stream, q):
        for line in iter(stream.readline, ""):
            q.put(line)
        q.put(None)

    def stderr_line(self, start, deadline=120):
        """The first stderr line that starts with ``start`` (AssertionError if the process ends first)."""
        while True:
            line = self.err.get(timeout=deadline)
            assert line is not None, f"track ended without printing {start!r}: {''.join(self.err_lines)}"
            self.err_lines.append(line)
            if line.startswith(start):
                return line.strip()

    def send(self, lines):
        self.proc.stdin.write("".join(line + "\n" for line in lines))
        self.proc.stdin.flush()

    def results(self, n, deadline=120):
        """The next ``n`` JSON lines of standard output, parsed."""
        import json

        rows = []
        for _ in range(n):
            line = self.out.get(timeout=deadline)
            assert line is not None, f"track ended early: {''.join(self.err_lines)}"
            rows.append(json.loads(line))
        return rows

    def finish(self, deadline=120):
        """Close the input and wait; returns the exit status."""
        self.proc.stdin.close()
        return self.proc.wait(timeout=deadline)

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
