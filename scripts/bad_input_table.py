"""Generate docs/bad-input.md by running every command on every kind of bad input it can meet.

    python scripts/bad_input_table.py [docs/bad-input.md]

Each case runs the real `lateralline` command in a sandbox holding a small
scenario file, a model file, a recording, the output of an earlier run and a
directory of the user's own files.  The table records the exit status, the
message (stderr), its number of lines, and whether every file of the sandbox
is byte for byte as before ("unchanged").  A case with an exit status other
than 2 (usage), 3 (bad input) or 4 (the system) -- 0, or 1 (a bug) -- more than
one line, or a changed sandbox is a defect; the script exits 1 then.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

BIN = Path(sys.executable).parent / "lateralline"
S = ["--set", "field.nx=41", "--set", "field.ny=21", "--set", "filter.grid_points=51", "--set", "mapping.kind=interpolation",
     "--set", "motion.duration_s=1"]
STUDIES = ("estimate", "control", "pod", "mapping", "place-sensors")


def _cases(full_disk, have_case=False):
    c = []
    for cmd in ("config show", *STUDIES, "build"):
        out = [] if cmd == "config show" else (["--out", "new.nc"] if cmd == "build" else ["--out", "new"])
        c += [
            (cmd, "unknown key", ["joukowski", "--set", "filter.grid_pointz=3", *out]),
            (cmd, "value of the wrong type", ["joukowski", "--set", "body.chord_m=abc", *out]),
            (cmd, "density 0", ["joukowski", "--set", "fluid.density_kg_m3=0", *out]),
            (cmd, "library alpha to 500 deg", ["joukowski", "--set", "library.alpha_max_deg=500", *out]),
            (cmd, "circulation 1e6 m^2/s", ["circle", "--set", "body.circulation_m2_s=1e6", *out]),
            (cmd, "sensors 1e-7 deg apart", ["joukowski", "--set", "sensors.angles_deg=[160, 160.0000001, 190, 200]", *out]),
            (cmd, "sample rate 0", ["joukowski", "--set", "motion.sample_rate_hz=0", *out]),
            (cmd, "negative duration", ["joukowski", "--set", "motion.duration_s=-1", *out]),
            (cmd, "empty sensor list", ["joukowski", "--set", "sensors.angles_deg=[]", *out]),
            (cmd, "validation_fraction 0", ["joukowski", "--set", "mapping.validation_fraction=0", *out]),
            (cmd, "field grid 1e5 x 1e5", ["joukowski", "--set", "field.nx=100000", "--set", "field.ny=100000", *out]),
            (cmd, "probe step 1e-9 deg", ["joukowski", "--set", "library.probe_step_deg=1e-9", *out]),
            (cmd, "1e5 panels", ["naca0012", "--set", "body.n_panels=100000", *out]),
            (cmd, "filter grid 4472^2", ["joukowski", "--set", "filter.grid_points=4472", *out]),
            (cmd, "diffusion 1e9", ["joukowski", "--set", "filter.diffusion=[1e9]", *out]),
            (cmd, "missing scenario file", ["nosuch.toml", *out]),
            (cmd, "scenario file not TOML", ["r.csv", *out]),
        ]
    for cmd in ("estimate", "control", "mapping", "place-sensors", "build"):
        out = ["--out", "new.nc"] if cmd == "build" else ["--out", "new"]
        c.append((cmd, "one components mode (cannot represent alpha)", ["joukowski", *S, "--set", "pod.n_modes=1", *out]))
    truth = ["--set", "truth.file='library:joukowski_viscous'"]
    for cmd in ("estimate", "control"):
        c += [
            (cmd, "truth library does not cover the motion", ["joukowski", *truth, "--set", "motion.amplitude_deg=10",
                                                              "--set", "control.alpha0_deg=10", "--out", "new"]),
            (cmd, "sensors off the truth library's wall", ["joukowski", *truth, "--set", "body.chord_m=0.25", "--out", "new"]),
            (cmd, "truth library of another field grid", ["joukowski", *truth, "--set", "field.nx=41", "--out", "new"]),
            (cmd, "unknown shipped truth library", ["joukowski", "--set", "truth.file='library:nosuch'", "--out", "new"]),
        ]
    c += [
        ("cfd", "unknown key", ["joukowski", "--set", "library.alpha_stepp_deg=4", "--out", "new"]),
        ("cfd", "a scheduler that does not answer", ["joukowski", "--scheduler", "tcp://127.0.0.1:9", "--out", "new"]),
        ("cfd", "--workers 0", ["joukowski", "--workers", "0", "--out", "new"]),
        ("cfd", "--out is a file", ["joukowski", "--out", "r.csv"]),
        ("cfd", "--out is a directory of other files", ["joukowski", "--out", "mine"]),
        ("wake", "one sensor", ["--sensors", "1", "--out", "new"]),
        ("wake", "negative noise", ["--noise", "-1", "--out", "new"]),
        ("wake", "unknown case", ["--case", "nosuch", "--out", "new"]),
        ("wake", "--out is a file", ["--sensors", "2", "--noise", "0.05", "--seeds", "1", "--out", "r.csv"]),
    ]
    for cmd in STUDIES:
        c += [
            (cmd, "--out is the scenario file", ["s.toml", *S, "--out", "s.toml"]),
            (cmd, "--out holds the scenario file", ["s.toml", *S, "--out", "."]),
            (cmd, "--out is a directory of other files", ["joukowski", *S, "--out", "mine"]),
            (cmd, "--out is another command's output", ["joukowski", *S, "--out", "old-cp" if cmd != "cp" else "old-est"]),
            (cmd, "--out is a file", ["joukowski", *S, "--out", "r.csv"]),
            (cmd, "stdout closed", ["joukowski", *S, ">&-"]),
        ]
    c += [
        ("build", "--out is the scenario file", ["s.toml", "--out", "s.toml"]),
        ("build", "--out is a file of another kind", ["s.toml", "--out", "r.csv"]),
        ("build", "--out is a directory", ["s.toml", "--out", "mine"]),
        ("build", "--out in a missing directory", ["s.toml", "--out", "nosuch/m.nc"]),
        ("build", "--out under a file", ["s.toml", "--out", "r.csv/m.nc"]),
        ("build", "stdout closed", ["s.toml", "--out", "new.nc", ">&-"]),
        ("track", "--output is the --input file", ["m.nc", "--input", "r.csv", "--output", "r.csv"]),
        ("track", "--output is the model file", ["m.nc", "--input", "r.csv", "--output", "m.nc"]),
        ("track", "--output is a file of another kind", ["m.nc", "--input", "r.csv", "--output", "s.toml"]),
        ("track", "model is a directory", ["mine", "--input", "r.csv"]),
        ("track", "model is not a model file", ["s.toml", "--input", "r.csv"]),
        ("track", "model from another scenario", ["m.nc", "--input", "r.csv", "--scenario", "circle"]),
        ("track", "--input missing", ["m.nc", "--input", "nosuch.csv"]),
        ("track", "--input not UTF-8 (Latin-1 byte)", ["m.nc", "--input", "latin1.csv"]),
        ("track", "stdin not UTF-8 (Latin-1 byte)", ["m.nc", "<", "latin1.csv"]),
        ("track", "label column", ["m.nc", "--input", "label.csv"]),
        ("track", "header only (no samples)", ["m.nc", "--input", "header.csv"]),
        ("track", "wrong number of fields", ["m.nc", "--input", "six.csv"]),
        ("track", "nanosecond timestamps", ["m.nc", "--input", "ns.csv", "--output", "new.jsonl"]),
        ("track", "time going back", ["m.nc", "--input", "back.csv", "--output", "new.jsonl"]),
        ("track", "stdin closed", ["m.nc", "<&-"]),
        ("track", "stdout closed", ["m.nc", "--input", "r.csv", ">&-"]),
        ("track", "--view port out of range", ["m.nc", "--input", "r.csv", "--view", "127.0.0.1:70000", "--output", "new.jsonl"]),
        ("track", "--view host:port not a number", ["m.nc", "--input", "r.csv", "--view", "localhost:http"]),
        ("track", "--foxglove port out of range", ["m.nc", "--input", "r.csv", "--foxglove", ":99999"]),
        ("init", "directory already holds scenario.toml", ["."]),
        ("init", "DIR is a file", ["r.csv"]),
        ("cp", "contour file that is not coordinates", ["s.toml"]),
        ("cp", "--panels 1e5", ["NACA0012", "--panels", "100000"]),
        ("cp", "--alpha nan", ["NACA0012", "--alpha", "nan"]),
        ("cp", "--out is a directory of other files", ["NACA0012", "--out", "mine"]),
        ("reproduce", "--out is a directory of other files", ["--quick", "--out", "mine"]),
        ("reproduce", "--out holds the working directory", ["--quick", "--out", ".."]),
    ]
    c += [  # issue 25: malformed files, nonsense values, unbounded work (at the end: the earlier rows keep their numbers)
        ("import", "empty .mat", ["empty.mat", "--out", "new.nc"]),
        ("import", ".npz members that are strings", ["str.npz", "--out", "new.nc"]),
        ("import", ".npz member of Python objects (pickle)", ["obj.npz", "--out", "new.nc"]),
        ("import", "empty VTK file", ["empty.vtk", "--out", "new.nc"]),
        ("import", "empty --parameters file", ["good.nc", "--parameters", "empty.csv", "--out", "new.nc"]),
        ("import", "binary --parameters file", ["good.nc", "--parameters", "binary.csv", "--out", "new.nc"]),
        ("import", "NaN in a netCDF u", ["nan.nc", "--out", "new.nc"]),
        ("import", "negative speed", ["negspeed.nc", "--out", "new.nc"]),
        ("import", "alpha = 1e308", ["bigalpha.nc", "--out", "new.nc"]),
        ("import", "NaN coordinate", ["nanx.nc", "--out", "new.nc"]),
        ("import", "file name with a newline", ["$'new\\nline.csv'", "--out", "new.nc"]),
        ("wake", "--seeds 1000000000", ["--sensors", "2", "--noise", "0.05", "--seeds", "1000000000", "--out", "new"]),
        ("cfd", "--workers 1000000", ["joukowski", "--workers", "1000000", "--out", "new"]),
        ("cfd", "scheduler ucx://", ["joukowski", "--scheduler", "ucx://127.0.0.1:1", "--out", "new"]),
        ("cfd", "scheduler tls://", ["joukowski", "--scheduler", "tls://127.0.0.1:1", "--out", "new"]),
        ("cfd", "scheduler http://", ["joukowski", "--scheduler", "http://127.0.0.1:1", "--out", "new"]),
        ("cfd", "scheduler ''", ["joukowski", "--scheduler", "''", "--out", "new"]),
        ("cfd", "scheduler tcp://[::1:1", ["joukowski", "--scheduler", "tcp://[::1:1", "--out", "new"]),
    ]
    if have_case:
        c += [
            ("import", "OpenFOAM field truncated (head -c 3000 U)", ["trU", "--out", "new.nc"]),
            ("import", "OpenFOAM points truncated", ["trP", "--out", "new.nc"]),
            ("import", "OpenFOAM points count 999999999999", ["huge", "--out", "new.nc"]),
            ("import", "OpenFOAM field of random bytes", ["rand", "--out", "new.nc"]),
            ("import", "--density -1", ["cav", "--density", "-1", "--out", "new.nc"]),
            ("import", "--density 0", ["cav", "--density", "0", "--out", "new.nc"]),
        ]
    if full_disk:
        c.append(("build", "full disk", ["s.toml", "--out", f"{full_disk}/m.nc"]))
        c.append(("estimate", "full disk", ["s.toml", "--out", f"{full_disk}/est"]))
    return c


def _state(root: Path):
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_file():
            out[str(p.relative_to(root))] = hashlib.sha256(p.read_bytes()).hexdigest()
        elif p.is_dir():
            out[str(p.relative_to(root)) + "/"] = ""
    return out



def _kept_output(before, after, args):
    """True when the one change is a new ``track --output`` file (the estimates made before the bad line)."""
    if "--output" not in args:
        return False
    name = args[args.index("--output") + 1]
    (b, bf), (a, af) = before, after
    added = set(a) - set(b)
    return bf == af and added == {name} and all(a.get(k) == v for k, v in b.items())

def _sandbox(root: Path):
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    run = lambda *a: subprocess.run([str(BIN), *a], cwd=root, env=env, capture_output=True, text=True, check=True)  # noqa: E731
    (root / "s.toml").write_text(run("config", "show", "joukowski", *S).stdout)
    run("build", "s.toml", "--out", "m.nc")
    run("cp", "NACA0012", "--out", "old-cp")
    run("estimate", "joukowski", *S, "--out", "old-est")
    (root / "r.csv").write_text("t,p1,p2,p3,p4\n0.0,45.1,43.9,40.2,41.0\n0.05,45.0,44.1,40.0,41.2\n")
    (root / "latin1.csv").write_bytes(b"t,p1,p2,p3,p4\n0.0,45.1,43.9,40.2,41.0\n0.05,45.0,44.1,40.0,41.2\xe9\n")
    (root / "label.csv").write_text("label,t,p1,p2,p3,p4\na,0.0,45.1,43.9,40.2,41.0\n")
    (root / "header.csv").write_text("t,p1,p2,p3,p4\n")
    (root / "six.csv").write_text("0.0,1,2,3,4,5,6\n")
    (root / "ns.csv").write_text("1700000000000000000,45.1,43.9,40.2,41.0\n1700000000050000000,45.0,44.1,40.0,41.2\n")
    (root / "back.csv").write_text("0.1,45.1,43.9,40.2,41.0\n0.05,45.0,44.1,40.0,41.2\n")
    (root / "mine").mkdir()
    (root / "mine" / "notes.txt").write_text("my own notes\n")
    (root / "scenario.toml").write_text((root / "s.toml").read_text())
    return _bad_files(root)


def _bad_files(root: Path):
    """The malformed inputs of issue 25; an OpenFOAM cavity and damaged copies of it where OpenFOAM is installed."""
    import re

    import h5py
    import numpy as np

    from lateralline.flow import SnapshotSet
    from lateralline.io import save_snapshots

    (root / "empty.mat").write_bytes(b"")
    np.savez(root / "str.npz", u=np.array(["a", "b"]), v=np.array(["c"]))
    np.savez(root / "obj.npz", u=np.array([{"a": 1}], dtype=object))
    (root / "empty.vtk").write_bytes(b"")
    (root / "empty.csv").write_bytes(b"")
    (root / "binary.csv").write_bytes(bytes(range(256)))
    x, y = np.linspace(0, 1, 5), np.linspace(0, 1, 4)
    save_snapshots(SnapshotSet(speed=np.array([0.3, 0.4]), alpha=np.array([0.0, 0.1]), x=x, y=y, mask=np.ones((4, 5), bool),
                               u=np.ones((2, 20)), v=np.zeros((2, 20))), root / "good.nc")
    for name, key, value in (("nan", "u", np.nan), ("negspeed", "speed", -1.0), ("bigalpha", "alpha", 1e308), ("nanx", "x", np.nan)):
        (root / f"{name}.nc").write_bytes((root / "good.nc").read_bytes())
        with h5py.File(root / f"{name}.nc", "r+") as f:
            a = f[key][...]
            a.flat[0] = value
            f[key][...] = a
    (root / "new\nline.csv").write_text("t,p1\n0,1\n")
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "io"))
    from foam_cases import run, write_cavity

    if not (shutil.which("blockMesh") and shutil.which("icoFoam")):
        return False
    case = write_cavity(root / "cav", n=10, end=0.02, every=2)
    run(case, "blockMesh")
    run(case, "icoFoam")
    for name in ("trU", "trP", "huge", "rand"):
        shutil.copytree(case, root / name)
    (root / "trU" / "0.02" / "U").write_bytes((case / "0.02" / "U").read_bytes()[:3000])
    pts = (case / "constant" / "polyMesh" / "points").read_bytes()
    (root / "trP" / "constant" / "polyMesh" / "points").write_bytes(pts[:3000])
    (root / "huge" / "constant" / "polyMesh" / "points").write_bytes(re.sub(rb"\n(\d+)\n\(", b"\n999999999999\n(", pts, count=1))
    (root / "rand" / "0.02" / "U").write_bytes(np.random.default_rng(0).bytes(16000))
    return True


def _full_disk():
    mnt = Path(tempfile.mkdtemp(prefix="lateralline-full-"))
    ok = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)], capture_output=True).returncode == 0
    return mnt if ok else None


def main(argv):
    path = Path(argv[0] if argv else Path(__file__).resolve().parents[1] / "docs" / "bad-input.md")
    full = _full_disk()
    rows, bad = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "work"
        root.mkdir()
        have_case = _sandbox(root)
        sub = root / "mine" / "sub"
        for cmd, kind, args in _cases(full, have_case):
            before = _state(root), (_state(full) if full else {})
            redirect = " ".join(a for a in args if a.startswith((">&", "<&", "<")))
            plain = [a for a in args if not a.startswith((">&", "<&", "<"))]
            if "<" in args:
                i = args.index("<")
                plain, redirect = args[:i], f"< {args[i + 1]}"
            shell = " ".join(["lateralline", *cmd.split(), *(f"'{a}'" if (" " in a or "[" in a) else a for a in plain)])
            cwd = sub if "'..'" in shell or " .." in shell else root
            if cwd == sub:
                sub.mkdir(exist_ok=True)
                before = _state(root), (_state(full) if full else {})
            res = subprocess.run(["bash", "-c", f"{shell.replace('lateralline', str(BIN), 1)} {redirect}"], cwd=cwd, capture_output=True,
                                 text=True, env=dict(os.environ, OPENBLAS_NUM_THREADS="1"), timeout=600)
            after = _state(root), (_state(full) if full else {})
            lines = [ln for ln in res.stderr.strip().splitlines() if ln.strip()]
            kept = _kept_output(before, after, args)
            ok = res.returncode in (2, 3, 4) and len(lines) == 1 and (before == after or kept) and "Traceback" not in res.stderr
            bad += not ok
            message = (lines[-1] if lines else "(nothing on stderr)").replace("|", "\\|").replace(str(root), "<dir>")
            if full:
                message = message.replace(str(full), "<full disk>")
                shell = shell.replace(str(full), "<full disk>")
            rows.append(f"| `{cmd}` | {kind} | `{(shell + ' ' + redirect).strip().replace('|', '/').replace(chr(10), chr(92) + 'n')}` | {res.returncode} | {len(lines)} | "
                        f"{'unchanged' if before == after else 'kept: the estimates before it' if kept else '**CHANGED**'} | {message} |")
    if full:
        subprocess.run(["umount", str(full)], capture_output=True)
    text = [
        "# Bad input: every command, every kind of bad input, one line and nothing written",
        "",
        "<!-- generated by `python scripts/bad_input_table.py`, which runs each command; do not edit -->",
        "",
        "Each row runs the command in a sandbox holding a small scenario file `s.toml` (and a copy `scenario.toml`), "
        "its model file `m.nc`, a recording `r.csv`, the outputs of an earlier `cp` (`old-cp/`) and `estimate` "
        "(`old-est/`), and a directory of the user's own files (`mine/`). "
        "*Files*: whether every file of the sandbox (and of the full disk) is byte for byte as before. "
        "The rule every row must follow: exit status 2 (usage error), 3 (bad input or data) or 4 (the system failed: "
        "[exit statuses](cli.md)), never 0 or 1 (a bug); one line on stderr; nothing written or overwritten, but for "
        "a stream that stops at a bad line: its new `--output` file keeps the estimates made before it (issue 25).",
        "",
        f"{len(rows)} cases, {len(rows) - bad} follow the rule." + ("" if full else " (The full-disk rows need root to mount a tmpfs; they were skipped.)"),
        "",
        "| command | bad input | command line | exit | lines | files | message |",
        "|---|---|---|---|---|---|---|",
        *rows,
    ]
    from lateralline.io.files import write_text

    write_text(path, "\n".join(text) + "\n")
    print(f"wrote {path}: {len(rows)} cases, {bad} break the rule")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
