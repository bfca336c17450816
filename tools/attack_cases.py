"""The cases of ``tools/attack.py``: issue 10's classes, every command, built from the shipped files.

Groups (the table's rows): ``files`` (non-regular files, size, links, encodings, nesting, through
every reading command), ``names`` (hostile names, labels and paths that become file names),
``values`` (NaN, inf, out-of-range and mistyped values in every kind), ``csv`` (bad CSV
trajectories and ``eval --points``), ``fis`` (.fis oddities, convert, migrate), ``cli`` (bad
options of every command), ``grid`` (sweep grids, schedulers, sweep folders), ``grade`` (hostile
submissions: each must be scored with a reason while grading goes on), ``kill`` (SIGKILL
mid-write, then a re-run) and ``race`` (two writers on one output).
Every case is deterministic except the kill moments, which are drawn from ``--seed``.
"""

from __future__ import annotations

import os
import random
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pandas as pd

from attack import REPO, Case, Ctx, Outcome, damaged, finish, kill_group

_TIPPER = (REPO / "rulebases/examples/tipper.toml").read_text(encoding="utf-8")
_TIPPER_FIS = (REPO / "rulebases/examples/tipper.fis").read_text(encoding="utf-8")
_PAPER_RB = (REPO / "rulebases/paper.toml").read_text(encoding="utf-8")
_STARTER = (REPO / "exercises/heading_five/starter.toml").read_text(encoding="utf-8")
_SOLUTION = (REPO / "exercises/heading_five/teacher/solution.toml").read_text(encoding="utf-8")

SCEN = """name = "{name}"
[trajectory]
{traj}
[simulation]
ts = {ts}
duration = {duration}
[initial]
pose = [1.1, 0.8, 0.0]
wheel_speeds = {speeds}
[robot]
wheel_radius = {radius}
axle_length = 0.07692307692307693
max_wheel_speed = 25.0
max_wheel_acceleration = 3.0
{extra}
"""


def scen(name: str = "s", traj: str = 'name = "paper_eq30"', ts: str = "0.1", duration: str = "5.0",
         speeds: str = "[0.0, 0.0]", radius: str = "0.02", extra: str = "") -> str:
    return SCEN.format(name=name, traj=traj, ts=ts, duration=duration, speeds=speeds, radius=radius, extra=extra)


def tipper(name: str = "tipper", old: str = "", new: str = "") -> str:
    text = _TIPPER.replace('name = "tipper"', f"name = {name}" if name.startswith(('"', "'")) else f'name = "{name}"')
    return text.replace(old, new) if old else text


def report_spec(label: str = "k", name: str = "r", extra: str = "", scenario: str = "@DATA@/scenarios/paper.toml",
                ctype: str = "kanayama") -> str:
    return f"""[report]
name = "{name}"
title = "t"
scenarios = ["{scenario}"]
metrics = ["total_error"]
tables = ["metrics"]
figures = ["paths"]
{extra}
[[controllers]]
label = "{label}"
type = "{ctype}"
"""


def sweep_spec(axes: str = 'location = "start.distance"\nlinspace = [0.0, 1.0, 3]', name: str = "w",
               extra: str = "", scenario: str = "@IN@/s.toml") -> str:
    return f"""name = "{name}"
scenario = "{scenario}"
controllers = ["kanayama"]
seed = 1
{extra}
[[axes]]
{axes}
"""


def deep_array(n: int) -> str:
    return "name = \"x\"\na = " + "[" * n + "]" * n + "\n"


def deep_tables(n: int) -> str:
    return "[" + ".".join(f"t{i}" for i in range(n)) + "]\nx = 1\n"


# ---------------------------------------------------------------- setup helpers

def fifo(name: str) -> Any:
    def setup(ctx: Ctx) -> None:
        os.mkfifo(ctx.inp / name)
    return setup


def link(name: str, target: str) -> Any:
    def setup(ctx: Ctx) -> None:
        os.symlink(ctx.sub(target), ctx.inp / name)
    return setup


def socket_file(name: str) -> Any:
    def setup(ctx: Ctx) -> None:
        s = socket.socket(socket.AF_UNIX)
        s.bind(str(ctx.inp / name))
        s.close()
    return setup


def folder(name: str) -> Any:
    def setup(ctx: Ctx) -> None:
        (ctx.inp / name).mkdir(parents=True, exist_ok=True)
    return setup


def big(name: str, size: int, head: bytes = b"# ") -> Any:
    def setup(ctx: Ctx) -> None:
        with open(ctx.inp / name, "wb") as fh:
            fh.write(head)
            fh.truncate(size)
    return setup


def chain(*fns: Any) -> Any:
    def setup(ctx: Ctx) -> None:
        for f in fns:
            f(ctx)
    return setup


def earlier(rel: str, content: str) -> Any:
    """An earlier output (must stay as it is if the command fails)."""
    def setup(ctx: Ctx) -> None:
        p = ctx.dir / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(content, encoding="utf-8")
    return setup


class Listener:
    """A TCP server in the harness that accepts and stays silent (or answers ``reply``)."""

    def __init__(self, reply: bytes = b"") -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.reply = reply
        self.port = self.sock.getsockname()[1]
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        held = []
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            held.append(conn)
            if self.reply:
                try:
                    conn.sendall(self.reply)
                except OSError:
                    pass


_LISTENERS: dict[str, Listener] = {}


def listener(kind: str) -> int:
    replies = {"silent": b"", "http": b"HTTP/1.1 200 OK\r\nContent-Length: 2\r\n\r\nok",
               "garbage": b"\xff" * 8 + b"\x00" * 64}
    if kind not in _LISTENERS:
        _LISTENERS[kind] = Listener(replies[kind])
    return _LISTENERS[kind].port


# ---------------------------------------------------------------- verify helpers

def nothing_in(*rels: str) -> Any:
    def verify(ctx: Ctx, res: Outcome) -> list[str]:
        out: list[str] = []
        if res.rc == 0:
            return out
        for rel in rels:
            p = ctx.dir / rel
            if p.is_dir() and any(x.name != ".workbench.lock" for x in p.rglob("*")):
                out.append(f"{rel}: written by a refused command: {sorted(x.name for x in p.rglob('*'))[:5]}")
            elif p.is_file() and res.rc != 0:
                out.append(f"{rel}: written by a refused command")
        return out
    return verify


def graded(n: int, zero: tuple[str, ...] = ()) -> Any:
    """``summary.csv`` has ``n`` rows; the submissions whose name contains any of ``zero`` score 0."""
    def verify(ctx: Ctx, res: Outcome) -> list[str]:
        p = ctx.dir / "out" / "summary.csv"
        if not p.is_file():
            return [f"no summary.csv (exit {res.rc})"]
        df = pd.read_csv(p)
        out = []
        if len(df) != n:
            out.append(f"summary.csv has {len(df)} rows, expected {n}: {list(df.iloc[:, 0])}")
        col = next((c for c in ("score", "total", "points") if c in df.columns), None)
        name = df.columns[0]
        if col is not None:
            for z in zero:
                rows = df[df[name].astype(str).str.contains(z, regex=False)]
                if len(rows) and (rows[col].astype(float) > 0).any():
                    out.append(f"submission {z!r} scored {list(rows[col])} (expected 0)")
        return out
    return verify


# ---------------------------------------------------------------- the cases

def file_cases() -> list[Case]:
    cs: list[Case] = []
    kinds = {"scenario": ["check", "@IN@/x.toml"], "run": ["run", "@IN@/x.toml", "-o", "out"],
             "rulebase": ["run", "@DATA@/scenarios/paper.toml", "-c", "fuzzy", "--rulebase", "@IN@/x.toml", "-o", "out"],
             "mpc": ["run", "@DATA@/scenarios/paper.toml", "-c", "mpc", "--mpc", "@IN@/x.toml", "-o", "out"],
             "eval": ["eval", "@IN@/x.toml", "service=1", "food=2"], "inspect": ["inspect", "@IN@/x.toml", "-o", "out"],
             "diff": ["diff", "@DATA@/rulebases/examples/tipper.toml", "@IN@/x.toml", "-o", "out"],
             "convert": ["convert", "@IN@/x.toml", "out/x.fis"], "migrate": ["migrate", "@IN@/x.toml"],
             "report": ["report", "@IN@/x.toml", "-o", "out"], "sweep": ["sweep", "@IN@/x.toml", "-o", "out", "--workers", "1"],
             "stability": ["stability", "@IN@/x.toml", "-o", "out"],
             "grade-ex": ["grade", "@IN@/x.toml", "@DATA@/exercises/heading_five/starter.toml", "-o", "out", "--workers", "1"]}
    specials = {"fifo": fifo("x.toml"), "devzero": link("x.toml", "/dev/zero"), "socket": socket_file("x.toml"),
                "dir": folder("x.toml"), "dangling": link("x.toml", "@IN@/nowhere.toml"),
                "loop": chain(link("x.toml", "@IN@/y.toml"), link("y.toml", "@IN@/x.toml")),
                "huge": big("x.toml", 20 * 1024 * 1024), "empty": big("x.toml", 0, b"")}
    for kname, argv in kinds.items():
        for sname, setup in specials.items():
            if kname in ("diff", "convert", "stability", "grade-ex", "mpc") and sname in ("socket", "loop", "empty"):
                continue
            cs.append(Case(f"files-{kname}-{sname}", "files", argv, setup=setup, expect="refuse", timeout=45))
    # encodings and nesting through check (and a run for the scenario)
    enc = {"badutf8": lambda t: t.encode() + b"\n# \xff\xfe\xc3\x28\n", "utf16": lambda t: t.encode("utf-16"),
           "nul": lambda t: t.encode().replace(b'name = "', b'name = "s\x00t', 1),
           "bom": lambda t: b"\xef\xbb\xbf" + t.encode(), "crlf": lambda t: t.replace("\n", "\r\n").encode(),
           "latin1": lambda t: t.replace('name = "', 'name = "caf\xe9', 1).encode("latin-1"),
           "binary": lambda t: bytes(range(256)) * 8}
    for ename, make in enc.items():
        ok = ename in ("bom", "crlf")
        cs.append(Case(f"files-enc-check-{ename}", "files", ["check", "@IN@/x.toml"], files={"x.toml": make(scen())},
                       expect="ok" if ok else "refuse"))
        cs.append(Case(f"files-enc-rulebase-{ename}", "files", ["eval", "@IN@/x.toml", "service=1", "food=2"],
                       files={"x.toml": make(_TIPPER)}, expect="ok" if ok else "refuse"))
    cs.append(Case("files-enc-fis-bom", "files", ["eval", "@IN@/x.fis", "service=1", "food=2"],
                   files={"x.fis": b"\xef\xbb\xbf" + _TIPPER_FIS.encode()}, expect="ok"))
    cs.append(Case("files-enc-fis-nul", "files", ["check", "@IN@/x.fis"],
                   files={"x.fis": _TIPPER_FIS.replace("Name='tipper'", "Name='pa\x00per'").encode()}, expect="refuse"))
    cs.append(Case("files-enc-fis-utf16", "files", ["check", "@IN@/x.fis"], files={"x.fis": _TIPPER_FIS.encode("utf-16")},
                   expect="refuse"))
    for n in (200, 5000, 100_000):
        cs.append(Case(f"files-deep-array-{n}", "files", ["check", "@IN@/x.toml"], files={"x.toml": deep_array(n)},
                       expect="refuse"))
        cs.append(Case(f"files-deep-inline-{n}", "files", ["check", "@IN@/x.toml"],
                       files={"x.toml": "a = " + "{b = " * n + "1" + "}" * n + "\n"}, expect="refuse"))
    cs.append(Case("files-deep-tables-3000", "files", ["check", "@IN@/x.toml"], files={"x.toml": deep_tables(3000)},
                   expect="refuse"))
    cs.append(Case("files-many-keys", "files", ["check", "@IN@/x.toml"],
                   files={"x.toml": scen() + "".join(f"k{i} = {i}\n" for i in range(60000))}, expect="refuse"))
    cs.append(Case("files-long-line", "files", ["check", "@IN@/x.toml"],
                   files={"x.toml": scen(name="a" * 1_500_000)}, expect="refuse"))
    cs.append(Case("files-missing", "files", ["check", "@IN@/nothere.toml"], expect="refuse"))
    cs.append(Case("files-many-args", "files", ["check"] + ["@IN@/x.toml"] * 300,
                   files={"x.toml": scen(duration="1e12")}, expect="refuse"))
    cs.append(Case("files-unknown-kind", "files", ["check", "@IN@/x.toml"], files={"x.toml": "a = 1\n"}, expect="refuse"))
    cs.append(Case("files-wrong-kind", "files", ["run", "@IN@/x.toml", "-o", "out"], files={"x.toml": tipper()},
                   expect="refuse"))
    cs.append(Case("files-txt-rulebase", "files", ["eval", "@IN@/x.txt", "service=1", "food=2"],
                   files={"x.txt": tipper()}, expect="any"))
    cs.append(Case("files-unreadable", "files", ["check", "@IN@/x.toml"], files={"x.toml": scen()},
                   setup=lambda ctx: (ctx.inp / "x.toml").chmod(0), expect="any"))
    return cs


HOSTILE = {"abs": "@CANARY@/ABSOLUTE", "dotdot": "../../../escaped", "slash": "a/b/c", "dot": ".", "dotdot-only": "..",
           "backslash": "..\\\\..\\\\win", "device": "CON", "long": "n" * 100, "unicode": "r\u00e9seau-\u2603-\u0627",
           "rtl": "x\u202eexe.gnp", "space": "  spaced  name ", "newline": "a\\nb", "tilde": "~/home", "glob": "*?[x]",
           "quote": "it's \\\"q\\\"", "empty": "", "percent": "%s%n%x", "dash": "-o", "hidden": ".hidden", "ctrl": "a\\u001bb"}


def name_cases() -> list[Case]:
    cs: list[Case] = []
    for hname, h in HOSTILE.items():
        cs.append(Case(f"names-inspect-{hname}", "names", ["inspect", "@IN@/x.toml", "-o", "out/a/b/c"],
                       files={"x.toml": tipper(h)}))
        cs.append(Case(f"names-variable-{hname}", "names", ["inspect", "@IN@/x.toml", "-o", "out"],
                       files={"x.toml": tipper(old="[inputs.food]", new=f'[inputs."{h}"]').replace(
                           'food = "rancid"', f'"{h}" = "rancid"').replace('food = "delicious"', f'"{h}" = "delicious"')}))
        cs.append(Case(f"names-run-{hname}", "names", ["run", "@IN@/s.toml"], files={"s.toml": scen(name=h)},
                       allowed=("runs",)))
        cs.append(Case(f"names-label-{hname}", "names", ["report", "@IN@/r.toml", "-o", "out"],
                       files={"r.toml": report_spec(label=h)}, timeout=60))
    for hname in ("abs", "dotdot", "slash", "unicode", "device", "dot"):
        h = HOSTILE[hname]
        cs.append(Case(f"names-diff-{hname}", "names", ["diff", "@DATA@/rulebases/examples/tipper.toml", "@IN@/x.toml", "-o", "out"],
                       files={"x.toml": tipper(h)}))
        cs.append(Case(f"names-sweep-{hname}", "names", ["sweep", "@IN@/w.toml", "--workers", "1"],
                       files={"w.toml": sweep_spec(name=h, axes=f'location = "start.distance"\nlabel = "{h}"\nlinspace = [0.0, 1.0, 2]'),
                              "s.toml": scen()}, allowed=("runs",), timeout=60))
        cs.append(Case(f"names-report-{hname}", "names", ["report", "@IN@/r.toml"], files={"r.toml": report_spec(name=h)},
                       allowed=("reports",), timeout=60))
        cs.append(Case(f"names-stability-{hname}", "names", ["stability", "@IN@/s.toml", "-c", "kanayama"],
                       files={"s.toml": scen(name=h)}, allowed=("runs",)))
        cs.append(Case(f"names-convert-{hname}", "names", ["convert", "@IN@/x.toml", "out/y.fis"], files={"x.toml": tipper(h)},
                       setup=folder("../out")))
    cs.append(Case("names-fis-nul", "names", ["inspect", "@IN@/x.fis", "-o", "out"],
                   files={"x.fis": _TIPPER_FIS.replace("Name='tipper'", "Name='pa\x00per'")}, expect="refuse"))
    cs.append(Case("names-toml-nul-escape", "names", ["inspect", "@IN@/x.toml", "-o", "out"],
                   files={"x.toml": tipper('"a\\u0000b"')}, expect="refuse"))
    cs.append(Case("names-out-is-file", "names", ["inspect", "@DATA@/rulebases/examples/tipper.toml", "-o", "out"],
                   setup=earlier("out", "precious\n"), expect="refuse"))
    return cs


def value_cases() -> list[Case]:
    cs: list[Case] = []
    bad_scen = {"nan-ts": scen(ts="nan"), "inf-duration": scen(duration="inf"), "neg-duration": scen(duration="-1"),
                "huge-duration": scen(duration="1e12"), "tiny-ts": scen(ts="1e-300"),
                "speeds-huge": scen(speeds="[1e308, -1e308]"), "speeds-fast": scen(speeds="[30.0, 30.0]"),
                "speeds-nan": scen(speeds="[nan, 0.0]"), "radius-huge": scen(radius="1e308"), "radius-zero": scen(radius="0"),
                "radius-string": scen(radius='"big"'), "speeds-short": scen(speeds="[0.0]"),
                "circle-tiny": scen(traj='name = "circle"\nradius = 1e-300\nspeed = 0.2\ncentre = [0, 0]'),
                "circle-inf": scen(traj='name = "circle"\nradius = inf\nspeed = 0.2'),
                "line-nan": scen(traj='name = "line"\nspeed = nan\nheading = 0.0'),
                "traj-unknown": scen(traj='name = "spiral"'), "traj-missing": scen(traj=""),
                "noise-neg": scen(extra="[disturbance]\npose_noise = [-1.0, 0.0, 0.0]"),
                "gain-bad": scen(extra="[disturbance]\nwheel_gain = [0.0, -1.0]"),
                "slip-one": scen(extra="[disturbance]\nslip = 1.0"), "delay-huge": scen(extra="[disturbance]\ndelay = 1e9"),
                "seed-neg": scen(extra="[disturbance]\nseed = -5"), "seed-float": scen(extra="[disturbance]\nseed = 1.5"),
                "pose-huge": scen().replace("[1.1, 0.8, 0.0]", "[1e300, 0.0, 0.0]"),
                "pose-inf": scen().replace("[1.1, 0.8, 0.0]", "[inf, 0.0, 0.0]"),
                "unknown-key": scen(duration="1e12", extra="[simulation2]\nfoo = 1"),
                "int-overflow": scen(extra="[disturbance]\nseed = 99999999999999999999"),
                "settle-nan": scen(extra="[metrics]\nsettling_band = nan")}
    for vname, text in bad_scen.items():
        cs.append(Case(f"values-run-{vname}", "values", ["run", "@IN@/s.toml", "-o", "out", "-c", "kanayama"],
                       files={"s.toml": text}, expect="any" if vname == "int-overflow" else "refuse", verify=nothing_in("out")))
    bad_rb = {"res-huge": ("resolution = 201", "resolution = 20001\n"), "res-nan": ("resolution = 201", "resolution = nan"),
              "refine-big": ("lookup_refinement = 4", "lookup_refinement = 1000"),
              "universe-inf": ("universe = [0.0, 30.0]", "universe = [0.0, inf]"),
              "universe-rev": ("universe = [0.0, 30.0]", "universe = [30.0, 0.0]"),
              "params-nan": ("[0.0, 5.0, 10.0]", "[nan, 5.0, 10.0]"), "params-short": ("[0.0, 5.0, 10.0]", "[0.0]"),
              "shape-eval": ('shape = "trimf", params = [0.0, 5.0, 10.0]', 'shape = "__import__(\'os\').system(\'touch /tmp/pwn\')", params = [0.0, 5.0, 10.0]'),
              "unknown-term": ('then = {tip = "cheap"}', 'then = {tip = "cheapest"}'),
              "weight-neg": ('then = {tip = "cheap"}', 'then = {tip = "cheap"}\nweight = -1'),
              "join-bad": ('join = "or"', 'join = "xor"'), "defuzz-bad": ('"centroid"', '"eval"'),
              "sigma-zero": ("[0.0, 1.5]", "[0.0, 0.0]"), "sigma-huge": ("[0.0, 1.5]", "[0.0, 1e308]")}
    for vname, (old, new) in bad_rb.items():
        cs.append(Case(f"values-eval-{vname}", "values", ["eval", "@IN@/x.toml", "service=1", "food=2"],
                       files={"x.toml": tipper(old=old, new=new)}, expect="any" if vname in ("res-huge", "sigma-huge") else "refuse"))
    two_big = tipper(old="resolution = 201\nlookup_refinement = 4", new="resolution = 20001\nlookup_refinement = 64")
    cs.append(Case("values-eval-two-input-heavy", "values", ["eval", "@IN@/x.toml", "service=1", "food=2"],
                   files={"x.toml": two_big}, expect="any"))
    cs.append(Case("values-eval-two-input-heavy-fast", "values", ["eval", "--engine", "fast", "--points", "@IN@/p.csv", "@IN@/x.toml"],
                   files={"x.toml": two_big, "p.csv": "service,food\n1,2\n3,4\n"}, expect="any"))
    for v in ("nan", "inf", "-inf", "abc", "1e400", "", "1,2", "0x10"):
        cs.append(Case(f"values-eval-input-{v or 'empty'}", "values",
                       ["eval", "@DATA@/rulebases/examples/tipper.toml", f"service={v}", "food=2"], expect="refuse"))
    cs.append(Case("values-eval-unknown-input", "values", ["eval", "@DATA@/rulebases/examples/tipper.toml", "nosuch=1"],
                   expect="refuse"))
    cs.append(Case("values-eval-no-eq", "values", ["eval", "@DATA@/rulebases/examples/tipper.toml", "service"], expect="refuse"))
    sets = {"nan": "kanayama.kx=nan", "inf": "kanayama.kx=inf", "str": "kanayama.kx=\"a\"", "syntax": "kanayama.kx=[",
            "unknown": "kanayama.nosuch=1", "noctl": "nosuch.kx=1", "nodot": "kx=1", "eval": "kanayama.kx=__import__('os')",
            "neg": "kanayama.kx=-1e308", "empty": "="}
    for sname, s in sets.items():
        cs.append(Case(f"values-set-{sname}", "values", ["run", "@DATA@/scenarios/paper.toml", "--set", s, "-o", "out"],
                       expect="refuse", verify=nothing_in("out")))
    mpc = {"margin-100": "margin = 100.0", "horizon-0": "horizon = 0", "horizon-huge": "horizon = 100000",
           "q-nan": "q = [nan, 1.0, 1.0]", "unknown": "foo = 1", "solver": 'solver = "os.system"'}
    for mname, m in mpc.items():
        cs.append(Case(f"values-mpc-{mname}", "values", ["run", "@DATA@/scenarios/paper.toml", "-c", "mpc_qp", "--mpc", "@IN@/m.toml",
                                                         "-o", "out"], files={"m.toml": m + "\n"}, expect="refuse"))
    rep = {"no-scen": report_spec(scenario="@IN@/none.toml"), "bad-ctl": report_spec(ctype="nosuch"),
           "dup-label": report_spec(extra="") + '[[controllers]]\nlabel = "k"\ntype = "samson"\n',
           "bad-metric": report_spec().replace('["total_error"]', '["nosuch", "__class__"]'),
           "bad-figure": report_spec().replace('["paths"]', '["paths", "../../x"]'),
           "unknown-key": report_spec(extra="foo = 1"), "scen-fifo": report_spec(scenario="@IN@/f.toml")}
    for rname, text in rep.items():
        cs.append(Case(f"values-report-{rname}", "values", ["report", "@IN@/r.toml", "-o", "out"], files={"r.toml": text},
                       setup=fifo("f.toml") if rname == "scen-fifo" else None, expect="refuse", verify=nothing_in("out")))
    ex = {"no-scen": "[exercise]\nname = \"e\"\ntitle = \"t\"\n[[scenarios]]\nname = \"p\"\nfile = \"none.toml\"\n",
          "bad-name": "[exercise]\nname = \"../e\"\ntitle = \"t\"\n", "bad-check": "[exercise]\nname = \"e\"\ntitle = \"t\"\n"
          "[[rubric]]\ncheck = \"__import__\"\npoints = 10\n", "neg-points": "[exercise]\nname = \"e\"\ntitle = \"t\"\n"
          "[[rubric]]\ncheck = \"validates\"\npoints = -10\n"}
    for ename, text in ex.items():
        cs.append(Case(f"values-exercise-{ename}", "values", ["grade", "@IN@/exercise.toml", "@DATA@/exercises/heading_five/starter.toml",
                                                              "-o", "out", "--workers", "1"], files={"exercise.toml": text},
                       expect="refuse", verify=nothing_in("out")))
    return cs


def csv_scen(path: str = "t.csv") -> str:
    return scen(traj=f'name = "csv"\npath = "{path}"')


def circle_csv(n: int = 200) -> str:
    import math

    return "t,x,y\n" + "".join(f"{i * 0.1:.3f},{math.cos(i * 0.02):.6f},{math.sin(i * 0.02):.6f}\n" for i in range(n))


def csv_cases() -> list[Case]:
    cs: list[Case] = []
    good = circle_csv()
    bad = {"header": good.replace("t,x,y", "time,x,y"), "nan": good.replace("0.100,", "nan,", 1),
           "inf": good.replace("0.998", "inf", 1), "back": good + "0.0,1,1\n", "dup-t": good + "19.900,1,1\n",
           "short": "t,x,y\n0,0,0\n1,1,1\n", "empty": "", "header-only": "t,x,y\n", "cols2": "t,x,y\n" + "0,1\n" * 10,
           "cols4": good.replace("\n0.100,", "\n0.100,1,", 1), "text": good.replace("0.200,", "abc,", 1),
           "long-field": "t,x,y\n" + "1" * 131_073 + ",0,0\n", "quoted": good.replace("0.100,", '"0.100",', 1),
           "far": good.replace("0.998", "1e300", 1), "huge-t": good + "1e20,0,0\n", "bom": "\ufeff" + good,
           "crlf": good.replace("\n", "\r\n"), "spaces": good.replace(",", " , "), "nul": good[:50] + "\x00" + good[50:],
           "straight-constant": "t,x,y\n" + "".join(f"{i},1,1\n" for i in range(10))}
    ok = {"bom", "crlf", "spaces", "quoted"}
    for cname, text in bad.items():
        cs.append(Case(f"csv-run-{cname}", "csv", ["run", "@IN@/s.toml", "-o", "out"],
                       files={"s.toml": csv_scen(), "t.csv": text}, expect="ok" if cname in ok else "any" if cname == "straight-constant" else "refuse"))
    cs.append(Case("csv-run-fifo", "csv", ["run", "@IN@/s.toml", "-o", "out"], files={"s.toml": csv_scen()}, setup=fifo("t.csv"),
                   expect="refuse"))
    cs.append(Case("csv-run-devzero", "csv", ["run", "@IN@/s.toml", "-o", "out"], files={"s.toml": csv_scen()},
                   setup=link("t.csv", "/dev/zero"), expect="refuse"))
    cs.append(Case("csv-run-abs-etc", "csv", ["check", "@IN@/s.toml"], files={"s.toml": csv_scen("/etc/shadow")}, expect="refuse"))
    cs.append(Case("csv-run-dir", "csv", ["check", "@IN@/s.toml"], files={"s.toml": csv_scen("..")}, expect="refuse"))

    def million(ctx: Ctx) -> None:
        with open(ctx.inp / "t.csv", "w") as fh:
            fh.write("t,x,y\n")
            fh.writelines(f"{i},{i * 1e-4:.4f},0\n" for i in range(1_000_001))
    cs.append(Case("csv-run-1m-plus-one", "csv", ["check", "@IN@/s.toml"], files={"s.toml": csv_scen()}, setup=million,
                   expect="refuse", timeout=30))
    cs.append(Case("csv-run-100k", "csv", ["run", "@IN@/s.toml", "-o", "out"],
                   files={"s.toml": csv_scen(), "t.csv": circle_csv(100_000)}, expect="ok", timeout=30))
    pts = {"nan": "service,food\nnan,1\n", "missing-col": "service\n1\n", "extra-col": "service,food,x\n1,2,3\n",
           "empty": "", "text": "service,food\na,b\n", "dup-col": "service,service,food\n1,2,3\n",
           "ragged": "service,food\n1,2\n3\n", "long": "service,food\n" + "1" * 200_000 + ",1\n",
           "inf": "service,food\ninf,1\n", "bom": "\ufeffservice,food\n1,2\n", "many-rows": "service,food\n" + "1,2\n" * 2_000_000}
    for pname, text in pts.items():
        cs.append(Case(f"csv-points-{pname}", "csv", ["eval", "@DATA@/rulebases/examples/tipper.toml", "--points", "@IN@/p.csv",
                                                      "--out", "out/r.csv"], files={"p.csv": text}, setup=folder("../out"),
                       expect="ok" if pname == "bom" else "any" if pname in ("many-rows", "extra-col") else "refuse", timeout=30))
    cs.append(Case("csv-points-fifo", "csv", ["eval", "@DATA@/rulebases/examples/tipper.toml", "--points", "@IN@/p.csv"],
                   setup=fifo("p.csv"), expect="refuse"))
    cs.append(Case("csv-points-out-dir", "csv", ["eval", "@DATA@/rulebases/examples/tipper.toml", "--points", "@IN@/p.csv",
                                                 "--out", "out"], files={"p.csv": "service,food\n1,2\n"}, setup=folder("../out"),
                   expect="refuse"))
    cs.append(Case("csv-points-out-missing-dir", "csv", ["eval", "@DATA@/rulebases/examples/tipper.toml", "--points",
                                                         "@IN@/p.csv", "--out", "out/no/such/r.csv"],
                   files={"p.csv": "service,food\n1,2\n"}, setup=folder("../out"), expect="any"))
    return cs


def fis(body_old: str = "", body_new: str = "") -> str:
    return _TIPPER_FIS.replace(body_old, body_new) if body_old else _TIPPER_FIS


def fis_cases() -> list[Case]:
    cs: list[Case] = []
    odd = {"dup-mf": fis("MF3='generous'", "MF3='cheap'"), "bad-range": fis("Range=[0 30]", "Range=[30 0]"),
           "nan-range": fis("Range=[0 30]", "Range=[0 NaN]"), "numrules-lie": fis("NumRules=3", "NumRules=30"),
           "nummfs-lie": fis("NumMFs=2", "NumMFs=9"), "rule-index": fis("3 2, 3 (1) : 2", "9 2, 3 (1) : 2"),
           "rule-weight": fis("3 2, 3 (1) : 2", "3 2, 3 (-5) : 2"), "rule-conn": fis("3 2, 3 (1) : 2", "3 2, 3 (1) : 7"),
           "no-rules": fis("[Rules]", "[Rulez]"), "no-system": fis("[System]", ""), "type-bad": fis("'mamdani'", "'neural'"),
           "unknown-mf": fis("'trimf'", "'evalmf'"), "mf-params-short": fis("[0 5 10]", "[0]"),
           "quote-name": fis("Name='service'", "Name='ser'vice'"), "unicode-name": fis("Name='service'", "Name='serv\u2603ce'"),
           "slash-name": fis("Name='tipper'", "Name='../../../escaped'"), "empty-name": fis("Name='tipper'", "Name=''"),
           "defuzz-bad": fis("'centroid'", "'__import__'"), "numinputs-lie": fis("NumInputs=2", "NumInputs=5"),
           "neg-inputs": fis("NumInputs=2", "NumInputs=-1"), "huge-count": fis("NumMFs=3", "NumMFs=99999999999", ),
           "dup-section": fis() + "\n[Input1]\nName='x'\nRange=[0 1]\nNumMFs=0\n", "crlf": fis().replace("\n", "\r\n"),
           "tabs": fis().replace(" ", "\t"), "sugeno-mamdani-mix": fis("'mamdani'", "'sugeno'")}
    ok = {"crlf", "tabs", "unicode-name"}
    for fname, text in odd.items():
        cs.append(Case(f"fis-check-{fname}", "fis", ["check", "@IN@/x.fis"], files={"x.fis": text},
                       expect="ok" if fname in ok else "any" if fname in ("slash-name", "numrules-lie", "quote-name") else "refuse"))
    cs.append(Case("fis-inspect-slash-name", "fis", ["inspect", "@IN@/x.fis", "-o", "out"], files={"x.fis": odd["slash-name"]}))
    rules = "".join(f"{1 + i % 3} {1 + i % 2}, {1 + i % 3} (1) : 1\n" for i in range(100_000))
    cs.append(Case("fis-100k-rules", "fis", ["check", "@IN@/x.fis"], files={"x.fis": fis("NumRules=3", "NumRules=100000").split("[Rules]")[0]
                                                                           + "[Rules]\n" + rules}, expect="any", timeout=30))
    # convert
    conv = {"snowman-toml-to-fis": (["convert", "@IN@/x.toml", "out/y.fis"],
                                    {"x.toml": tipper(old="[inputs.food]", new='[inputs."range error \u2603"]').replace(
                                        "food = ", '"range error \u2603" = ')}),
            "quote-term-to-fis": (["convert", "@IN@/x.toml", "out/y.fis"], {"x.toml": tipper(old="terms.cheap", new="terms.\"ch'eap\"").replace('"cheap"', "\"ch'eap\"")}),
            "to-existing-dir": (["convert", "@DATA@/rulebases/examples/tipper.toml", "out/adir.fis"], {}),
            "to-existing-file": (["convert", "@DATA@/rulebases/examples/tipper.toml", "out/keep.fis"], {}),
            "force-dir": (["convert", "--force", "@DATA@/rulebases/examples/tipper.toml", "out/adir.fis"], {}),
            "bad-ext": (["convert", "@DATA@/rulebases/examples/tipper.toml", "out/y.exe"], {}),
            "same-file": (["convert", "--force", "@IN@/x.toml", "@IN@/x.toml"], {"x.toml": tipper()}),
            "no-parent": (["convert", "@DATA@/rulebases/examples/tipper.toml", "out/none/y.fis"], {}),
            "fis-dup-to-toml": (["convert", "@IN@/x.fis", "out/y.toml"], {"x.fis": odd["dup-mf"]}),
            "out-dev-full": (["convert", "--force", "@DATA@/rulebases/examples/tipper.toml", "/dev/full"], {}),
            "paper-to-fis": (["convert", "@DATA@/rulebases/paper.toml", "out/p.fis"], {}),
            "sugeno-roundtrip": (["convert", "@DATA@/rulebases/examples/tipper_sugeno.fis", "out/s.toml"], {})}
    for cname, (argv, files) in conv.items():
        def setup(ctx: Ctx) -> None:
            (ctx.dir / "out" / "adir.fis").mkdir(parents=True)
            (ctx.dir / "out" / "keep.fis").write_text(_TIPPER_FIS)
        cs.append(Case(f"fis-convert-{cname}", "fis", argv, files=files, setup=setup,
                       allowed=("out", "in/x.toml") if cname == "same-file" else ("out",),
                       expect="ok" if cname in ("paper-to-fis", "sugeno-roundtrip") else
                       "any" if cname in ("same-file", "quote-term-to-fis", "no-parent") else "refuse"))
    old_form = _PAPER_RB.replace("[binding]", "[oldbinding]")
    mig = {"fifo": ([], fifo("x.toml")), "link-out": ([], link("x.toml", "@CANARY@/victim.toml")),
           "bad-toml": ({"x.toml": "a = [\n"}, None), "dir": ([], folder("x.toml")), "big": ([], big("x.toml", 5 << 20)),
           "nul": ({"x.toml": "name = \"a\x00\"\n"}, None), "fis": ({"x.fis": _TIPPER_FIS}, None), "oldish": ({"x.toml": old_form}, None)}
    for mname, (files, setup) in mig.items():
        target = "@IN@/x.fis" if mname == "fis" else "@IN@/x.toml"
        cs.append(Case(f"fis-migrate-{mname}", "fis", ["migrate", target], files=dict(files) if files else {}, setup=setup,
                       expect="any" if mname in ("fis", "oldish") else "refuse"))
    return cs


def cli_cases() -> list[Case]:
    P, T = "@DATA@/scenarios/paper.toml", "@DATA@/rulebases/examples/tipper.toml"
    argvs = {"run-ctl": ["run", P, "-c", "nosuch", "-o", "out"], "run-ctl-eval": ["run", P, "-c", "__import__('os')", "-o", "out"],
             "run-out-file": ["run", P, "-o", "in/keep.txt"], "run-engine": ["run", P, "--engine", "x"],
             "run-no-arg": ["run"], "run-rb-missing": ["run", P, "-c", "fuzzy", "--rulebase", "none.toml", "-o", "out"],
             "run-out-null": ["run", P, "-o", "/dev/null"], "run-out-proc": ["run", P, "-o", "/proc/self"],
             "run-out-readonly": ["run", P, "-o", "ro/out"],   # as root this is writable: "any"
             "stab-method": ["stability", P, "--method", "rk4"], "stab-ctl": ["stability", P, "-c", "nosuch", "-o", "out"],
             "stab-out-file": ["stability", P, "-o", "in/keep.txt", "-c", "kanayama"],
             "inspect-at-nan": ["inspect", T, "--at", "service=nan", "-o", "out"],
             "inspect-at-unknown": ["inspect", T, "--at", "nosuch=1", "-o", "out"],
             "inspect-at-bad": ["inspect", T, "--at", "service"], "eval-engine": ["eval", T, "--engine", "numba", "service=1"],
             "diff-same-missing": ["diff", T, "none.toml"], "diff-out-file": ["diff", T, T, "-o", "in/keep.txt"],
             "bench-only": ["bench", "--only", "nosuch"], "bench-json-dir": ["bench", "--quick", "--only", "nosuch", "--json", "out"],
             "bench-json-missing-dir": ["bench", "--only", "inputs", "--quick", "--json", "out/none/b.json"],
             "sweep-workers-0": ["sweep", "@DATA@/sweeps/initial_offset.toml", "--workers", "0", "-o", "out"],
             "sweep-workers-neg": ["sweep", "@DATA@/sweeps/initial_offset.toml", "--workers", "-3", "-o", "out"],
             "sweep-workers-huge": ["sweep", "@DATA@/sweeps/initial_offset.toml", "--workers", "100000", "--limit", "1", "-o", "out"],
             "sweep-limit-neg": ["sweep", "@DATA@/sweeps/initial_offset.toml", "--limit", "-1", "-o", "out", "--workers", "1"],
             "sweep-limit-0": ["sweep", "@DATA@/sweeps/initial_offset.toml", "--limit", "0", "-o", "out", "--workers", "1"],
             "sweep-ctl": ["sweep", "@DATA@/sweeps/initial_offset.toml", "-c", "nosuch", "-o", "out"],
             "sweep-format": ["sweep", "@DATA@/sweeps/initial_offset.toml", "--format", "xlsx", "-o", "out"],
             "grade-workers-0": ["grade", "@DATA@/exercises/heading_five", "@DATA@/exercises/heading_five/starter.toml",
                                 "--workers", "0", "-o", "out"],
             "grade-no-subs": ["grade", "@DATA@/exercises/heading_five", "-o", "out"],
             "grade-sub-missing": ["grade", "@DATA@/exercises/heading_five", "none.toml", "-o", "out", "--workers", "1"],
             "grade-ex-missing": ["grade", "none", "@DATA@/exercises/heading_five/starter.toml", "-o", "out"],
             "grade-out-file": ["grade", "@DATA@/exercises/heading_five", "@DATA@/exercises/heading_five/starter.toml",
                                "-o", "in/keep.txt", "--workers", "1"],
             "report-out-file": ["report", "@DATA@/reports/paper.toml", "-o", "in/keep.txt"],
             "report-missing": ["report", "none.toml", "-o", "out"], "check-none": ["check"],
             "unknown-cmd": ["compare", "a", "b"], "bad-option": ["run", P, "--frobnicate"],
             "migrate-none": ["migrate", "none.toml"], "convert-same-ext": ["convert", T, "out/x.toml"]}
    cs = []
    for name, argv in argvs.items():
        def setup(ctx: Ctx) -> None:
            (ctx.inp / "keep.txt").write_text("precious\n")
            ro = ctx.dir / "ro"
            ro.mkdir()
            ro.chmod(0o500)
        expect = "any" if name in ("convert-same-ext", "grade-sub-missing", "run-out-readonly", "bench-json-missing-dir",
                                   "sweep-limit-0") else "refuse"
        cs.append(Case(f"cli-{name}", "cli", argv, setup=setup, expect=expect, timeout=60,
                       allowed=("out", "ro") if name == "run-out-readonly" else ("out",)))
    return cs


def grid_cases() -> list[Case]:
    S = {"s.toml": scen()}
    axes = {"three-1000": 'location = "start.distance"\nlinspace = [1.0, 2.0, 1000]\n[[axes]]\nlocation = "start.bearing"\n'
                          'linspace = [1.0, 2.0, 1000]\n[[axes]]\nlocation = "start.heading"\nlinspace = [1.0, 2.0, 1000]',
            "count-1e8": 'location = "start.distance"\nlinspace = [1.0, 2.0, 1e8]',
            "count-1e12": 'location = "start.distance"\nlinspace = [1.0, 2.0, 1e12]',
            "count-nan": 'location = "start.distance"\nlinspace = [1.0, 2.0, nan]',
            "count-inf": 'location = "start.distance"\nlinspace = [1.0, 2.0, inf]',
            "count-frac": 'location = "start.distance"\nlinspace = [1.0, 2.0, 2.5]',
            "count-neg": 'location = "start.distance"\nlinspace = [1.0, 2.0, -3]',
            "start-nan": 'location = "start.distance"\nlinspace = [nan, 2.0, 3]',
            "values-many": 'location = "start.distance"\nvalues = [' + ", ".join(str(i * 1e-6) for i in range(200_001)) + "]",
            "values-empty": 'location = "start.distance"\nvalues = []',
            "random-inf": 'location = "start.distance"\nrandom = "uniform"\nlow = -1e308\nhigh = 1e308',
            "random-int-huge": 'location = "disturbance.seed"\nrandom = "integers"\nlow = 0\nhigh = 1e300',
            "loc-eval": 'location = "__class__.__mro__"\nvalues = [1, 2]', "loc-unknown": 'location = "scenario.nosuch"\nvalues = [1, 2]',
            "loc-deep": 'location = "' + ".".join(["a"] * 5000) + '"\nvalues = [1]',
            "both": 'location = "start.distance"\nvalues = [1.0]\nlinspace = [1.0, 2.0, 3]',
            "value-nan": 'location = "start.distance"\nvalues = [nan, 1.0]',
            "ts-bad": 'location = "scenario.simulation.ts"\nvalues = [0.1, -1.0, 1e-300]',
            "label-dup": 'location = "start.distance"\nlabel = "a"\nvalues = [1.0]\n[[axes]]\nlocation = "start.bearing"\nlabel = "a"\nvalues = [1.0]'}
    cs = []
    for name, ax in axes.items():
        expect = "any" if name == "ts-bad" else "refuse"
        cs.append(Case(f"grid-{name}", "grid", ["sweep", "@IN@/w.toml", "-o", "out", "--workers", "1", "--limit", "1"],
                       files={"w.toml": sweep_spec(axes=ax), **S}, expect=expect, timeout=30))
    cs.append(Case("grid-samples-huge", "grid", ["sweep", "@IN@/w.toml", "-o", "out", "--workers", "1", "--limit", "1"],
                   files={"w.toml": sweep_spec(extra="samples = 1e15"), **S}, expect="refuse"))
    cs.append(Case("grid-samples-times-grid", "grid", ["sweep", "@IN@/w.toml", "-o", "out", "--workers", "1", "--limit", "1"],
                   files={"w.toml": sweep_spec(extra="samples = 1000000", axes='location = "start.distance"\nlinspace = [0.0, 1.0, 1000]'), **S},
                   expect="refuse"))
    for kind in ("silent", "http", "garbage"):
        for cmd in ("sweep", "grade"):
            argv = (["sweep", "@IN@/w.toml", "-o", "out", "--scheduler", f"tcp://127.0.0.1:@PORT-{kind}@"] if cmd == "sweep" else
                    ["grade", "@DATA@/exercises/heading_five", "@DATA@/exercises/heading_five/starter.toml", "-o", "out",
                     "--scheduler", f"tcp://127.0.0.1:@PORT-{kind}@"])
            cs.append(Case(f"grid-scheduler-{cmd}-{kind}", "grid", argv, files=dict(S, **{"w.toml": sweep_spec()}),
                           expect="refuse", timeout=25, verify=nothing_in("out")))
    for addr in ("tcp://256.1.1.1:1", "tcp://localhost:0", "nosuch://x", "tcp://[::1", "tcp://127.0.0.1:1", "tcp://" + "a" * 300 + ":1"):
        cs.append(Case(f"grid-scheduler-addr-{addr[:16].replace('/', '_')}", "grid",
                       ["sweep", "@IN@/w.toml", "-o", "out", "--scheduler", addr], files=dict(S, **{"w.toml": sweep_spec()}),
                       expect="refuse", timeout=25))
    # sweep folders
    def spoil(kind: str) -> Any:
        def setup(ctx: Ctx) -> None:
            out = ctx.dir / "out"
            r = subprocess.run([sys.executable, "-m", "workbench", "sweep", str(ctx.inp / "w.toml"), "-o", str(out), "--workers", "1",
                                "--no-report"], cwd=ctx.dir, env=ctx.env(), capture_output=True, timeout=120)
            if r.returncode != 0:
                raise RuntimeError(f"setup sweep failed: {r.stderr[-300:]!r}")
            if kind == "json":
                (out / "sweep.json").write_text("{not json", encoding="utf-8")
            elif kind == "runs":
                (out / "runs.csv").write_text("garbage,header\n1,2\n", encoding="utf-8")
            elif kind == "json-name":
                import json as _json

                meta = _json.loads((out / "sweep.json").read_text())
                meta["name"] = "../../escaped"
                (out / "sweep.json").write_text(_json.dumps(meta))
            elif kind == "link":
                (out / "runs.csv").unlink()
                os.symlink(ctx.canary / "victim.csv", out / "runs.csv")
            elif kind == "half-line":
                with open(out / "runs.csv", "a") as fh:
                    fh.write("999,ok,1.")
        return setup
    W = dict(S, **{"w.toml": sweep_spec()})
    for kind in ("json", "runs", "json-name", "link", "half-line"):
        for mode in ("resume", "report-only"):
            argv = ["sweep", "@IN@/w.toml", "-o", "out", "--workers", "1"] + (["--report-only"] if mode == "report-only" else [])
            expect = "any" if kind in ("half-line", "json-name") else "refuse"   # the spec given names the report
            cs.append(Case(f"grid-folder-{kind}-{mode}", "grid", argv, files=W, setup=spoil(kind), expect=expect, timeout=60,
                           verify=_consistent_sweep if expect == "any" else None))
    cs.append(Case("grid-parquet", "grid", ["sweep", "@IN@/w.toml", "-o", "out", "--workers", "1", "--format", "parquet"], files=W,
                   expect="ok", timeout=60))
    cs.append(Case("grid-report-only-empty", "grid", ["sweep", "@IN@/w.toml", "-o", "out", "--report-only"], files=W,
                   setup=folder("../out"), expect="refuse"))
    return cs


def _consistent_sweep(ctx: Ctx, res: Outcome) -> list[str]:
    p = ctx.dir / "out" / "runs.csv"
    if res.rc != 0 or not p.is_file():
        return []
    df = pd.read_csv(p)
    if "run_id" in df.columns and df["run_id"].duplicated().any():
        return [f"runs.csv has duplicate run ids: {int(df['run_id'].duplicated().sum())}"]
    return []


def grade_cases() -> list[Case]:
    """Each submission set is graded with the starter next to it: every entry must get a row."""
    EX = "@DATA@/exercises/heading_five"
    subs: dict[str, tuple[dict[str, Any], Any, tuple[str, ...], int]] = {
        "fifo": ({}, fifo("subs/fifo.toml"), ("fifo",), 2),
        "devzero": ({}, link("subs/zero.toml", "/dev/zero"), ("zero",), 2),
        "link-solution": ({}, link("subs/sol.toml", "@DATA@/exercises/heading_five/teacher/solution.toml"), (), 2),
        "link-dir": ({}, link("subs/d", "@DATA@/exercises/heading_five/teacher"), (), 2),
        "dotfile": ({"subs/.hidden.toml": _STARTER}, None, (), 2),
        "huge": ({}, big("subs/huge.toml", 50 << 20), ("huge",), 2),
        "badutf8": ({"subs/bad.toml": _STARTER.encode() + b"\n# \xff\n"}, None, ("bad",), 2),
        "bom": ({"subs/bom.toml": b"\xef\xbb\xbf" + _STARTER.encode()}, None, (), 2),
        "nul": ({"subs/nul.toml": _STARTER.replace('name = "heading_five"', 'name = "a\\u0000b"')}, None, ("nul",), 2),
        "eval-name": ({"subs/ev.toml": _STARTER.replace('name = "heading_five"', 'name = "__import__(\'os\').system(\'touch @CANARY@/pwned\')"')}, None, (), 2),
        "newline-filename": ({"subs/a\nb.toml": _STARTER}, None, (), 2),
        "dash-filename": ({"subs/-o.toml": _STARTER}, None, (), 2),
        "html-name": ({"subs/x.toml": _STARTER.replace('name = "heading_five"', 'name = "<script>alert(1)</script>"')}, None, (), 2),
        "unlock": ({"subs/u.toml": _STARTER.replace("universe = [0.0, 1.0]", "universe = [0.0, 2.0]", 1)}, None, ("u.toml",), 2),
        "deep": ({"subs/deep.toml": deep_array(100_000)}, None, ("deep",), 2),
        "res-huge": ({"subs/r.toml": _STARTER.replace("resolution = 201", "resolution = 20001").replace("lookup_refinement = 16", "lookup_refinement = 64")}, None, (), 2),
        "empty": ({"subs/e.toml": ""}, None, ("e.toml",), 2),
        "dir-named-toml": ({}, folder("subs/x.toml"), (), 2),
        "python": ({"subs/x.py": "import os\nos.system('touch /tmp/pwn')\n"}, None, (), 2),
        "exercise-itself": ({}, link("subs/ex.toml", "@DATA@/exercises/heading_five/exercise.toml"), ("ex",), 2),
        "fis-bad": ({"subs/f.fis": fis("[Rules]", "[Rulez]")}, None, ("f.fis",), 2),
        "many-rules": ({"subs/m.toml": _STARTER + "".join('\n[[rules]]\nif = {heading_error = "Z"}\nthen = {omega = "Z"}\n' for _ in range(5000))}, None, (), 2),
        "same-name-two-folders": ({"subs/a/s.toml": _STARTER, "subs/b/s.toml": _SOLUTION}, None, (), 3),
        "solution-copy-cache": ({"subs/s.toml": _SOLUTION}, None, (), 2),
        "unreadable": ({"subs/u.toml": _STARTER}, lambda ctx: (ctx.inp / "subs/u.toml").chmod(0), (), 2),
        "link-loop": ({}, chain(link("subs/l1.toml", "@IN@/subs/l2.toml"), link("subs/l2.toml", "@IN@/subs/l1.toml")), (), 2),
    }
    cs = []
    for name, (files, setup, zero, rows) in subs.items():
        files = {**files, "subs/starter.toml": _STARTER}

        def mk(setup: Any = setup) -> Any:
            def s(ctx: Ctx) -> None:
                (ctx.inp / "subs").mkdir(exist_ok=True)
                if setup is not None:
                    setup(ctx)
            return s
        n = rows + (1 if name == "link-loop" else 0)
        cs.append(Case(f"grade-{name}", "grade", ["grade", EX, "@IN@/subs", "-o", "out", "--workers", "1", "--no-figures"],
                       files=files, setup=mk(), expect="ok", timeout=90, verify=graded(n, zero)))
    return cs


# ---------------------------------------------------------------- kill and race trials

def _cmd(kind: str) -> list[str]:
    return {"report": ["report", "@IN@/r.toml", "-o", "out"],
            "sweep": ["sweep", "@IN@/w.toml", "-o", "out", "--workers", "1"],
            "sweep-par": ["sweep", "@IN@/w.toml", "-o", "out", "--workers", "2"],
            "sweep-parquet": ["sweep", "@IN@/w.toml", "-o", "out", "--workers", "1", "--format", "parquet"],
            "grade": ["grade", "@DATA@/exercises/heading_five", "@IN@/subs", "-o", "out", "--workers", "1"],
            "run": ["run", "@DATA@/scenarios/paper.toml", "-c", "kanayama", "samson", "mpc", "-o", "out"],
            "convert": ["convert", "--force", "@DATA@/rulebases/paper.toml", "out/p.fis"],
            "inspect": ["inspect", "@DATA@/rulebases/paper.toml", "-o", "out"],
            "stability": ["stability", "@DATA@/scenarios/paper.toml", "-c", "mpc", "kanayama", "-o", "out"]}[kind]


def _kill_files() -> dict[str, Any]:
    return {"r.toml": report_spec() + '[[controllers]]\nlabel = "m"\ntype = "mpc"\n', "s.toml": scen(duration="10.0"),
            "w.toml": sweep_spec(axes='location = "start.distance"\nlinspace = [0.0, 1.0, 12]'),
            "subs/a.toml": _STARTER, "subs/b.toml": _SOLUTION, "subs/c.toml": _STARTER.replace("heading_five", "c")}


def kill_runner(kind: str, delay: float) -> Any:
    def runner(ctx: Ctx) -> Outcome:
        (ctx.dir / "out").mkdir(exist_ok=True)
        proc = ctx.start(_cmd(kind))
        time.sleep(delay)
        kill_group(proc)
        proc.communicate()
        first = damaged_after_kill(ctx.dir / "out")
        res = ctx.run(_cmd(kind), timeout=120)
        res.notes += [f"LOST after kill at {delay:.2f} s: {d}" for d in first]
        if kind.startswith("sweep") and res.rc == 0:
            res.notes += [f"LOST: {x}" for x in _sweep_rows(ctx, 12)]
        return res
    return runner


def damaged_after_kill(out: Path) -> list[str]:
    """Damaged visible outputs (hidden staging folders and temp files of a killed writer are allowed;
    the next run must clean them, which the final check sees)."""
    return [d for d in damaged(out) if not d.startswith(".") and "temporary" not in d]


def _sweep_rows(ctx: Ctx, n: int) -> list[str]:
    out = ctx.dir / "out"
    try:
        import json as _json

        import workbench.sweep.store as store

        fmt = _json.loads((out / "sweep.json").read_text(encoding="utf-8")).get("format", "csv")
        df = store.load_runs(out, fmt)
    except Exception as exc:  # noqa: BLE001
        return [f"cannot load runs: {type(exc).__name__}: {exc}"]
    bad = []
    if df["run_id"].duplicated().any():
        bad.append(f"duplicate run ids after resume: {int(df['run_id'].duplicated().sum())}")
    if df["run_id"].nunique() != n:
        bad.append(f"{df['run_id'].nunique()} distinct runs, expected {n}")
    return bad


def race_runner(kind: str) -> Any:
    def runner(ctx: Ctx) -> Outcome:
        (ctx.dir / "out").mkdir(exist_ok=True)
        a = ctx.start(_cmd(kind))
        time.sleep(0.3)
        b = ctx.start(_cmd(kind))
        ra, rb = finish(a, 150), finish(b, 150)
        res = Outcome(max(ra.rc or 0, rb.rc or 0) if 0 in (ra.rc, rb.rc) else ra.rc, ra.out + rb.out, ra.err + rb.err,
                      max(ra.seconds, rb.seconds), ra.hung or rb.hung)
        if 0 not in (ra.rc, rb.rc):
            res.notes.append(f"LOST: neither writer finished: {ra.rc}, {rb.rc}: {rb.err[-200:]}")
        res.rc = 0 if 0 in (ra.rc, rb.rc) else res.rc
        refused = [r for r in (ra, rb) if r.rc == 2]
        for r in refused:
            if "lock" not in r.err.lower() and "in use" not in r.err.lower() and "another" not in r.err.lower():
                res.notes.append(f"second writer refused without naming the holder: {r.err.strip()[-200:]}")
        if kind.startswith("sweep"):
            res.notes += [f"LOST: {x}" for x in _sweep_rows(ctx, 12)]
        return res
    return runner


def kill_cases(seed: int) -> list[Case]:
    rng = random.Random(seed)
    cs = []
    plan = {"report": 4, "sweep": 4, "sweep-par": 3, "sweep-parquet": 3, "grade": 4, "run": 2, "convert": 1, "inspect": 2,
            "stability": 2}
    for kind, n in plan.items():
        for i in range(n):
            delay = round(rng.uniform(1.0, 6.0), 2)
            cs.append(Case(f"kill-{kind}-{i}", "kill", _cmd(kind), files=_kill_files(), runner=kill_runner(kind, delay),
                           timeout=180, expect="ok"))
    for kind in ("report", "sweep", "sweep-parquet", "grade", "run", "inspect"):
        cs.append(Case(f"race-{kind}", "race", _cmd(kind), files=_kill_files(), runner=race_runner(kind), timeout=200, expect="ok"))
    return cs


def all_cases(seed: int) -> list[Case]:
    cases = file_cases() + name_cases() + value_cases() + csv_cases() + fis_cases() + cli_cases() + grid_cases() + grade_cases()
    cases += kill_cases(seed)
    for c in cases:
        if any("@PORT-" in a for a in c.argv):
            c.argv = [_port(a) for a in c.argv]
    return cases


def _port(arg: str) -> str:
    for kind in ("silent", "http", "garbage"):
        arg = arg.replace(f"@PORT-{kind}@", str(listener(kind))) if f"@PORT-{kind}@" in arg else arg
    return arg
