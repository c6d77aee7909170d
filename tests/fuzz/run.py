"""Bounded coverage-guided fuzzing of the parsers with atheris: ``python tests/fuzz/run.py [SECONDS] [TARGET ...]``.

Each target runs in its own process for SECONDS (default 10) starting from a
copy of its corpus in ``tests/fuzz/corpus/<target>/`` (new inputs are not
written back unless ``--grow`` is given).  Exit status 0 if no target crashed
(an exception other than lateralline's domain errors, or a signal), else 1,
with the crashing input saved under ``tests/fuzz/crashes/``.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _child(name, seconds, corpus):
    import atheris

    with atheris.instrument_imports(include=["lateralline"]):
        import targets
    target = targets.TARGETS[name]
    crashes = HERE / "crashes"
    crashes.mkdir(exist_ok=True)
    max_len = 1 << 17 if name == "model_file" else 1 << 12  # a model file of the corpus is 60 kB
    atheris.Setup([sys.argv[0], f"-max_total_time={seconds}", f"-artifact_prefix={crashes}/{name}-", "-rss_limit_mb=4096",
                   f"-max_len={max_len}", str(corpus)], target)
    atheris.Fuzz()


def main(argv):
    if argv and argv[0] == "--child":
        sys.path.insert(0, str(HERE))
        _child(argv[1], int(argv[2]), argv[3])
        return 0
    grow = "--grow" in argv
    argv = [a for a in argv if a != "--grow"]
    seconds = int(argv[0]) if argv and argv[0].isdigit() else 10
    names = [a for a in argv if not a.isdigit()] or ["scenario", "contour", "model_file", "stream"]
    failed = []
    for name in names:
        src = HERE / "corpus" / name
        work = src if grow else Path(tempfile.mkdtemp(prefix=f"fuzz-{name}-"))
        if not grow:
            shutil.copytree(src, work, dirs_exist_ok=True)
        res = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--child", name, str(seconds), str(work)],
                             capture_output=True, text=True)
        tail = [ln for ln in res.stderr.splitlines() if ln.startswith("#") or "Done" in ln or "ERROR" in ln or "Error" in ln]
        status = "ok" if res.returncode == 0 else f"CRASH (exit {res.returncode})"
        print(f"fuzz {name}: {status}; {tail[-1] if tail else ''}")
        if res.returncode != 0:
            failed.append(name)
            print("\n".join(res.stderr.splitlines()[-40:]))
        if not grow:
            shutil.rmtree(work, ignore_errors=True)
    print(f"fuzz: {len(names) - len(failed)} of {len(names)} targets ran without a crash")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
