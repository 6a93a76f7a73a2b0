"""The C API against Python, bit for bit, through the C test ``tests/c/test_capi.c``.

The test builds the static library (``cargo build --release -p pmsm-fcs-capi``), writes a
recorded state set and the decisions ``pmsm_fcs.Controller`` makes on it for every strategy
at every horizon it allows, with both costs (l1, the paper's, and l2), plus switching
weights, angle offsets, the accumulated IM cost, a salient motor, sphere decoding's node
budget (small enough to be hit) and its warm start (``decide(..., previous=...)``: chained
from the previous decision as a drive runs it, or given sequences of any length). It
compiles the C test with ``cc`` against the library, runs it, and checks its report: every
decision equal (state, cost bits, counts per level, limited, fault, budget_hit, the
sequence), the error checks and the closed loop in C passed.
"""

from __future__ import annotations

import math
import re
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

import pmsm_fcs as pf
from pmsm_fcs import bench, bench_capi
from pmsm_fcs.bench import cbuild

#: Subprocesses and builds: part of the slow set (deselect with -m 'not slow').
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]

PAPER = pf.MotorParams.paper()
#: Ld != Lq, another DC link, limit, pole pairs and inertia.
SALIENT = pf.MotorParams(rs=0.4, ld=3e-3, lq=7e-3, psi_f=0.09, p=3, j=0.002, b=1e-4,
                         vdc=540.0, i_max=25.0)  # fmt: skip


#: Warm-start modes of a configuration (the C test's codes): ``cold`` decides without a
#: warm start (``pmsm_fcs_decide``); ``chain`` gives each decision the previous one's
#: ``sequence`` (``pmsm_fcs_decide_warm``, the state set in order, as a drive runs it);
#: ``given`` gives each decision a recorded sequence (:func:`given_previous`).
WARM_MODES = {"cold": 0, "chain": 1, "given": 2}


def configs() -> list[tuple[str, pf.MotorParams, dict]]:
    """Every strategy at every horizon with both costs (defaults otherwise), each strategy's
    default horizon (horizon 0 in C), sphere decoding warm-started at every horizon, and
    the options on a few of them. ``warm`` (default ``cold``) is a key of WARM_MODES."""
    out = []
    for strategy, (lo, hi) in pf.reference.HORIZONS.items():
        for h in range(lo, hi + 1):
            out.append((f"{strategy}-{h}", PAPER, {"strategy": strategy, "horizon": h}))
            out.append((f"{strategy}-{h}-l2", PAPER,
                        {"strategy": strategy, "horizon": h, "cost": "l2"}))  # fmt: skip
        out.append((f"{strategy}-default", PAPER, {"strategy": strategy, "horizon": None}))
    lo, hi = pf.reference.HORIZONS["sphere"]
    for h in range(lo, hi + 1):
        for cost in ("l1", "l2"):
            opts = {"strategy": "sphere", "horizon": h, "cost": cost, "warm": "chain"}
            out.append((f"sphere-{h}-{cost}-warm", PAPER, opts))
    out += [
        ("im-2-accumulated", PAPER, {"strategy": "im", "horizon": 2, "im_cost": "accumulated"}),
        ("im-3-accumulated-sw", PAPER,
         {"strategy": "im", "horizon": 3, "im_cost": "accumulated", "lambda_sw": 0.02}),
        ("im-3-accumulated-l2", PAPER,
         {"strategy": "im", "horizon": 3, "im_cost": "accumulated", "cost": "l2"}),
        ("single-sw-offset", PAPER,
         {"strategy": "single", "horizon": 1, "lambda_sw": 0.5, "angle_offset": 1.0}),
        ("full-2-sw", PAPER, {"strategy": "full", "horizon": 2, "lambda_sw": 0.1}),
        ("full-3-l2-sw", PAPER, {"strategy": "full", "horizon": 3, "lambda_sw": 0.1, "cost": "l2"}),
        ("bnb-3-sw-offset", PAPER,
         {"strategy": "bnb", "horizon": 3, "lambda_sw": 0.05, "angle_offset": 0.5}),
        ("im-2-offset-ts50", PAPER,
         {"strategy": "im", "horizon": 2, "angle_offset": 0.25, "ts": 50e-6}),
        # Sphere decoding with a switching weight (both zero vectors searched), offsets.
        ("sphere-4-l2-sw-warm", PAPER, {"strategy": "sphere", "horizon": 4, "cost": "l2",
                                        "lambda_sw": 0.05, "warm": "chain"}),
        ("sphere-6-sw-offset", PAPER, {"strategy": "sphere", "horizon": 6, "lambda_sw": 0.2,
                                       "angle_offset": 0.5}),
        # Node budgets small enough to be hit (the minimum, 9 x horizon, and others).
        ("sphere-10-budget-min", PAPER, {"strategy": "sphere", "horizon": 10, "node_budget": 90}),
        ("sphere-10-l2-budget-min-warm", PAPER, {"strategy": "sphere", "horizon": 10,
                                                 "cost": "l2", "node_budget": 90, "warm": "chain"}),
        ("sphere-8-l2-budget-300-warm", PAPER, {"strategy": "sphere", "horizon": 8, "cost": "l2",
                                                "node_budget": 300, "warm": "chain"}),
        ("sphere-5-budget-100", PAPER, {"strategy": "sphere", "horizon": 5, "node_budget": 100}),
        # The beam (its best sequence the first radius), also with a budget it fills.
        ("sphere-10-l2-sw-beam-24-budget-2500-warm", PAPER,
         {"strategy": "sphere", "horizon": 10, "cost": "l2", "lambda_sw": 0.146,
          "node_budget": 2500, "beam_width": 24, "warm": "chain"}),
        ("sphere-6-beam-64-budget-min", PAPER, {"strategy": "sphere", "horizon": 6,
                                                "beam_width": 64, "node_budget": 54}),
        # Geyer and Quevedo's bound, with a budget it meets and alone, and with the beam.
        ("sphere-10-l2-sw-relaxed-budget-1500-warm", PAPER,
         {"strategy": "sphere", "horizon": 10, "cost": "l2", "lambda_sw": 0.366,
          "node_budget": 1500, "relaxed_bound": True, "warm": "chain"}),
        ("sphere-6-l2-sw-relaxed", PAPER, {"strategy": "sphere", "horizon": 6, "cost": "l2",
                                           "lambda_sw": 0.146, "relaxed_bound": True}),
        ("sphere-8-l2-sw-relaxed-beam-8-warm", PAPER,
         {"strategy": "sphere", "horizon": 8, "cost": "l2", "lambda_sw": 0.585,
          "relaxed_bound": True, "beam_width": 8, "warm": "chain"}),
        ("sphere-8-l2-beam-3-given", PAPER, {"strategy": "sphere", "horizon": 8, "cost": "l2",
                                             "beam_width": 3, "warm": "given"}),
        ("sphere-3-l2-budget-large", PAPER, {"strategy": "sphere", "horizon": 3, "cost": "l2",
                                             "node_budget": 16_777_216}),
        # Given warm starts of every length (none, one state, past the horizon), also to
        # the strategies that ignore them.
        ("sphere-5-given", PAPER, {"strategy": "sphere", "horizon": 5, "warm": "given"}),
        ("sphere-10-l2-given", PAPER,
         {"strategy": "sphere", "horizon": 10, "cost": "l2", "warm": "given"}),
        ("sphere-7-l2-budget-200-given", PAPER, {"strategy": "sphere", "horizon": 7, "cost": "l2",
                                                 "node_budget": 200, "warm": "given"}),
        ("bnb-3-given", PAPER, {"strategy": "bnb", "horizon": 3, "warm": "given"}),
        ("im-2-given", PAPER, {"strategy": "im", "horizon": 2, "warm": "given"}),
        ("salient-single", SALIENT, {"strategy": "single", "horizon": 1}),
        ("salient-full-3", SALIENT, {"strategy": "full", "horizon": 3, "ts": 20e-6}),
        ("salient-im-2", SALIENT, {"strategy": "im", "horizon": 2}),
        ("salient-bnb-4-sw", SALIENT, {"strategy": "bnb", "horizon": 4, "lambda_sw": 0.3}),
        ("salient-sphere-6-l2-warm", SALIENT,
         {"strategy": "sphere", "horizon": 6, "cost": "l2", "ts": 20e-6, "warm": "chain"}),
        ("salient-sphere-9-sw-warm", SALIENT,
         {"strategy": "sphere", "horizon": 9, "lambda_sw": 0.3, "warm": "chain"}),
    ]  # fmt: skip
    return out


def given_previous(n_states: int) -> list[list[int]]:
    """The warm starts of the ``given`` configurations, one per state: random sequences of
    0 to 12 states (none, a single state: no warm start; longer than horizon + 1: the rest
    unread), drawn once."""
    rng = np.random.default_rng(1515)
    return [[int(u) for u in rng.integers(0, 8, int(rng.integers(0, 13)))]
            for _ in range(n_states)]  # fmt: skip


def state_set() -> list[tuple]:
    """Measurements: every 40th period of the bench's closed-loop run (start-up at the
    current limit, load steps), random ones beyond the limit and at any angle and speed,
    and special values (NaN, inf, angles large enough for the platform's sine, zero)."""
    recorded, _ = bench.record_states()
    rows = [tuple(recorded[k][i].item() for k in bench.STATE_FIELDS)
            for i in range(0, len(recorded["i_d"]), 40)]  # fmt: skip
    rng = np.random.default_rng(15)
    for _ in range(250):
        i_d, i_q = rng.uniform(-14.0, 14.0, 2)
        theta = rng.uniform(-20.0, 20.0)
        w_e = rng.uniform(-3000.0, 3000.0)
        i_d_ref, i_q_ref = rng.uniform(-12.0, 12.0, 2)
        rows.append((i_d, i_q, theta, w_e, i_d_ref, i_q_ref, int(rng.integers(0, 8))))
    nan, inf = math.nan, math.inf
    special = [
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0),
        (0.0, 1.5, 0.3, 418.9, 0.0, 2.0, 4),  # the README's decision
        (0.0, 0.0, 0.0, 0.0, 0.0, 5.0, 7),
        (9.99, -9.99, 1.0, 2000.0, 10.0, -10.0, 3),
        (30.0, 30.0, 2.0, 1000.0, 0.0, 5.0, 1),  # far beyond the limit: limited
        (-25.0, 12.0, -1.0, -1500.0, 0.0, 0.0, 6),
        (1.0, 2.0, 3.0e6, 400.0, 0.0, 3.0, 2),  # |theta| >= 2^20: the platform's sine
        (1.0, 2.0, -7.5e12, 400.0, 0.0, 3.0, 5),
        (1.0, 2.0, 0.5, 1.0e5, 0.0, 3.0, 2),  # w_e ts large
        (5e-324, -5e-324, 1e-310, 0.0, 0.0, 0.0, 0),  # subnormals
        (nan, 0.0, 0.0, 0.0, 0.0, 1.0, 1),
        (0.0, inf, 0.0, 0.0, 0.0, 1.0, 4),
        (0.0, 0.0, nan, 0.0, 0.0, 1.0, 2),
        (0.0, 0.0, 0.0, -inf, 0.0, 1.0, 5),
        (0.0, 0.0, 0.0, 0.0, nan, 1.0, 6),
        (0.0, 0.0, 0.0, 0.0, 0.0, -inf, 3),
        (1e308, 0.0, 0.0, 0.0, 0.0, 0.0, 0),
    ]
    return rows + special


def _hex(x: float) -> str:
    return f"{struct.unpack('<Q', struct.pack('<d', float(x)))[0]:016x}"


def decisions(ctrl: pf.Controller, states: list[tuple], warm: str) -> list:
    """Python's decisions on ``states`` in order, with the warm start of mode ``warm``;
    returns (previous given, decision) pairs (previous None: ``decide`` without it)."""
    out = []
    given = given_previous(len(states))
    last = None
    for k, s in enumerate(states):
        previous = {"cold": None, "chain": last, "given": given[k]}[warm]
        d = ctrl.decide(*s) if previous is None else ctrl.decide(*s, previous=previous)
        out.append((previous, d))
        last = list(d.sequence)
    return out


def write_vectors(path: Path) -> tuple[int, int]:
    """The vectors file the C test reads; returns (configurations, decisions)."""
    states = state_set()
    lines = ["pmsm-fcs-capi-vectors 4", f"states {len(states)}"]
    for s in states:
        lines.append("s " + " ".join(_hex(v) for v in s[:6]) + f" {s[6]}")
    cases = configs()
    for name, motor, opts in cases:
        kwargs = {"ts": 30e-6, "lambda_sw": 0.0, "im_cost": "terminal", "angle_offset": 0.0,
                  "cost": "l1", "node_budget": None, "beam_width": None,
                  "relaxed_bound": False}  # fmt: skip
        kwargs.update(opts)
        warm = kwargs.pop("warm", "cold")
        ctrl = pf.Controller(motor, **kwargs)
        horizon = 0 if kwargs["horizon"] is None else kwargs["horizon"]
        node_budget = 0 if kwargs["node_budget"] is None else kwargs["node_budget"]
        beam_width = 0 if kwargs["beam_width"] is None else kwargs["beam_width"]
        relaxed_bound = int(kwargs["relaxed_bound"])
        m = [motor.rs, motor.ld, motor.lq, motor.psi_f]
        rest = [motor.j, motor.b, motor.vdc, motor.i_max]
        lines.append(
            f"config {name} "
            + " ".join(_hex(v) for v in m)
            + f" {motor.p} "
            + " ".join(_hex(v) for v in rest)
            + f" {bench_capi.STRATEGY_CODES[kwargs['strategy']]} {horizon}"
            f" {bench_capi.IM_COST_CODES[kwargs['im_cost']]}"
            f" {bench_capi.COST_CODES[kwargs['cost']]} {node_budget} {beam_width}"
            f" {relaxed_bound} "
            + " ".join(_hex(kwargs[k]) for k in ("ts", "lambda_sw", "angle_offset"))
            + f" {WARM_MODES[warm]}"
        )
        for previous, d in decisions(ctrl, states, warm):
            if warm == "given":
                lines.append(f"p {len(previous)} " + " ".join(str(u) for u in previous))
            ev = " ".join(str(e) for e in d.evaluations)
            seq = " ".join(str(u) for u in d.sequence)
            lines.append(f"d {d.state} {_hex(d.cost)} {len(d.evaluations)} {ev} "
                         f"{int(d.limited)} {int(d.fault)} {int(d.budget_hit)} "
                         f"{len(d.sequence)} {seq}")  # fmt: skip
    path.write_text("\n".join(lines) + "\n")
    return len(cases), len(states) * len(cases)


@pytest.fixture(scope="module")
def c_report(tmp_path_factory):
    work = tmp_path_factory.mktemp("capi")
    lib = bench_capi.build_library(ROOT)
    exe = bench_capi.compile_c([ROOT / "tests" / "c" / "test_capi.c"], work / "test_capi",
                               lib, ROOT)  # fmt: skip
    vectors = work / "vectors.txt"
    n_configs, n_decisions = write_vectors(vectors)
    proc = subprocess.run([str(exe), str(vectors)], capture_output=True, text=True,
                          timeout=600)  # fmt: skip
    return proc, n_configs, n_decisions


def test_the_c_test_passes(c_report):
    proc, _, _ = c_report
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "RESULT: PASS (0 failed checks)" in proc.stdout, proc.stdout
    assert "FAIL" not in proc.stdout.replace("RESULT: PASS", ""), proc.stdout
    assert "errors: ok" in proc.stdout
    assert "lifetime: ok" in proc.stdout


def test_every_python_decision_is_repeated_bit_for_bit(c_report):
    proc, n_configs, n_decisions = c_report
    m = re.search(r"vectors: (\d+) configs, (\d+) decisions, (\d+) mismatches", proc.stdout)
    assert m, proc.stdout
    assert (int(m[1]), int(m[2]), int(m[3])) == (n_configs, n_decisions, 0), proc.stdout
    per_config = re.findall(r"config (\S+): (\d+) decisions, (\d+) mismatches, (\d+) budget "
                            r"hits, (\d+) warm starts", proc.stdout)  # fmt: skip
    assert [c[0] for c in per_config] == [c[0] for c in configs()]
    assert all(c[2] == "0" for c in per_config), per_config
    # Every strategy at every horizon it allows was among them, with either cost.
    names = {c[0] for c in per_config}
    for strategy, (lo, hi) in pf.reference.HORIZONS.items():
        for h in range(lo, hi + 1):
            assert {f"{strategy}-{h}", f"{strategy}-{h}-l2"} <= names
    # C counted the budget hits and warm starts Python's decisions imply.
    states = state_set()
    given = given_previous(len(states))
    for (name, _, opts), (_, _, _, _, warm) in zip(configs(), per_config):
        mode = opts.get("warm", "cold")
        want = {"cold": 0, "given": sum(len(g) >= 2 for g in given)}.get(mode)
        if want is not None:
            assert int(warm) == want, name
    expected_hits = {name: int(hits) for name, _, _, hits, _ in per_config}
    assert expected_hits == budget_hits_in_python()


_BUDGET_HITS: dict[str, int] = {}


def budget_hits_in_python() -> dict[str, int]:
    """Python's budget hits per configuration on the state set (computed once)."""
    if not _BUDGET_HITS:
        states = state_set()
        for name, motor, opts in configs():
            kwargs = {k: v for k, v in opts.items() if k != "warm"}
            ctrl = pf.Controller(motor, **kwargs)
            pairs = decisions(ctrl, states, opts.get("warm", "cold"))
            _BUDGET_HITS[name] = sum(d.budget_hit for _, d in pairs)
    return dict(_BUDGET_HITS)


def test_the_vectors_hit_the_budget_and_the_warm_start_changes_the_counts():
    # Without these the bit-for-bit claim would not cover the budget and warm-start paths.
    hits = budget_hits_in_python()
    for name in ("sphere-10-budget-min", "sphere-10-l2-budget-min-warm",
                 "sphere-8-l2-budget-300-warm", "sphere-5-budget-100",
                 "sphere-7-l2-budget-200-given"):  # fmt: skip
        assert hits[name] >= 20, (name, hits[name])
    # Only sphere decoding can hit a budget; a huge one is never hit.
    assert all(n == 0 for name, n in hits.items() if "sphere" not in name)
    assert hits["sphere-3-l2-budget-large"] == 0
    # The warm start changes the counts, and the decision only when the budget is hit:
    # chained and cold decisions within the budget have the same states.
    states = state_set()
    for cost in ("l1", "l2"):
        ctrl = pf.Controller(PAPER, strategy="sphere", horizon=6, cost=cost)
        pairs = list(zip(decisions(ctrl, states, "cold"), decisions(ctrl, states, "chain")))
        within = [(c, w) for (_, c), (_, w) in pairs if not (c.budget_hit or w.budget_hit)]
        assert len(within) >= 300, len(within)  # most of the 601 states
        assert all(c.state == w.state and c.cost == w.cost for c, w in within)
        assert sum(c.evaluations != w.evaluations for c, w in within) > 100
    given = given_previous(len(states))
    assert {len(g) for g in given} == set(range(13))


def test_the_state_set_reaches_the_limit_the_faults_and_the_platform_sine():
    # Without these the bit-for-bit claim would not cover the fallback paths.
    ctrl = pf.Controller(PAPER, strategy="im", horizon=2)
    decisions = [ctrl.decide(*s) for s in state_set()]
    assert sum(d.limited for d in decisions) >= 3
    assert sum(d.fault for d in decisions) >= 6
    assert any(abs(s[2]) >= 2.0**20 and math.isfinite(s[2]) for s in state_set())


def test_the_closed_loop_in_c_tracks(c_report):
    proc, _, _ = c_report
    loops = re.findall(r"closed loop (\S+): i_d error mean (\S+) rms (\S+) A, i_q error mean "
                       r"(\S+) rms (\S+) A", proc.stdout)  # fmt: skip
    want = ["single", "im-2", "full-2", "bnb-3", "bnb-3-l2", "sphere-5-warm",
            "sphere-10-l2-warm"]  # fmt: skip
    assert [row[0] for row in loops] == want, proc.stdout
    speed = re.findall(r"closed loop speed \((PI|ESO)\): speed (\S+) rad/s \(reference (\S+)\)",
                       proc.stdout)  # fmt: skip
    assert [s[0] for s in speed] == ["PI", "ESO"], proc.stdout
    for _, w, w_ref in speed:
        assert abs(float(w) - float(w_ref)) < 1.0


def test_header_is_self_contained_c_and_cpp(tmp_path):
    # The header compiles alone as C99 and as C++ (cpp_compat), warnings as errors.
    src = tmp_path / "h.c"
    src.write_text('#include "pmsm_fcs.h"\nint main(void) { return PMSM_FCS_OK; }\n')
    cc = bench_capi._tool("cc")
    for lang, std in (("c", "-std=c99"), ("c++", "-std=c++11")):
        subprocess.run([cc, "-x", lang, std, "-Wall", "-Wextra", "-Werror", "-pedantic",
                        "-fsyntax-only", "-I", str(ROOT / "include"), str(src)],
                       check=True)  # fmt: skip


@pytest.mark.parametrize("sphere", [0, 1], ids=["im-2", "sphere-5-l2"])
def test_the_firmware_example_runs_on_the_host(tmp_path, sphere):
    lib = bench_capi.build_library(ROOT)
    src = ROOT / "examples" / "c"
    # The example as written (IM-2), or with its FIRMWARE_SPHERE switch on.
    step = tmp_path / "step.c"
    step.write_text(f'#define FIRMWARE_SPHERE {sphere}\n#include "{src / "firmware_step.c"}"\n')
    exe = bench_capi.compile_c([step, src / "host_main.c"], tmp_path / "firmware", lib,
                               ROOT)  # fmt: skip
    proc = subprocess.run([str(exe)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    m = re.search(r"speed (\S+) rad/s \(reference (\S+)\), i_q \S+ A, 0 reports, (\d+) "
                  r"budget hits", proc.stdout)  # fmt: skip
    assert m, proc.stdout
    assert abs(float(m[1]) - float(m[2])) < 0.5
    if not sphere:
        assert m[3] == "0"  # IM never has a budget


def test_the_readme_c_example_prints_what_it_says(tmp_path):
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```c\n(.*?)```", text, flags=re.S)
    assert blocks, "README has no C example"
    code = blocks[0]
    assert len(code.strip().splitlines()) <= 14
    (tmp_path / "example.c").write_text(code)
    exe = bench_capi.compile_c([tmp_path / "example.c"], tmp_path / "example",
                               bench_capi.build_library(ROOT), ROOT)  # fmt: skip
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    promised = re.search(r"printf\(.*\);\s*/\*\s*(.*?)\s*\*/", code)[1]
    assert out.strip() == promised
    # And Python agrees on the same decision.
    d = pf.Controller(PAPER, strategy="im", horizon=2).decide(0.0, 1.5, 0.3, 418.9, 0.0, 2.0, 4)
    assert promised == f"{d.state} {d.cost:.4f} {d.evaluations[0]}+{d.evaluations[1]} 0"


def test_the_shared_library_decides_through_ctypes():
    # The route of the PLECS skeleton (and of any loader): the cdylib, symbols by name.
    import ctypes

    bench_capi.build_library(ROOT)
    suffix = {"darwin": "dylib", "win32": "dll"}.get(__import__("sys").platform, "so")
    so = ctypes.CDLL(str(bench_capi.target_dir(ROOT) / "release" / f"libpmsm_fcs_capi.{suffix}"))
    so.pmsm_fcs_controller_size.restype = ctypes.c_size_t
    size = so.pmsm_fcs_controller_size()
    assert size == 2048
    so.pmsm_fcs_error_message.restype = ctypes.c_char_p
    assert so.pmsm_fcs_error_message(5).startswith(b"horizon is not allowed")

    class Motor(ctypes.Structure):
        _fields_ = [("rs", ctypes.c_double), ("ld", ctypes.c_double), ("lq", ctypes.c_double),
                    ("psi_f", ctypes.c_double), ("p", ctypes.c_uint32), ("j", ctypes.c_double),
                    ("b", ctypes.c_double), ("vdc", ctypes.c_double),
                    ("i_max", ctypes.c_double)]  # fmt: skip

    class Config(ctypes.Structure):
        _fields_ = [(n, ctypes.c_uint32) for n in
                    ("size", "strategy", "horizon", "im_cost", "cost", "node_budget",
                     "beam_width", "relaxed_bound")] + [
                    (n, ctypes.c_double) for n in ("ts", "lambda_sw", "angle_offset")]  # fmt: skip

    class Measurement(ctypes.Structure):
        _fields_ = [(n, ctypes.c_double) for n in
                    ("i_d", "i_q", "theta_e", "w_e", "i_d_ref", "i_q_ref")] + [
                    ("applied", ctypes.c_uint32)]  # fmt: skip

    class Decision(ctypes.Structure):
        _fields_ = [("state", ctypes.c_uint32), ("horizon", ctypes.c_uint32),
                    ("cost", ctypes.c_double), ("evaluations", ctypes.c_uint32 * 10),
                    ("sequence_len", ctypes.c_uint32), ("sequence", ctypes.c_uint8 * 10),
                    ("limited", ctypes.c_bool), ("fault", ctypes.c_bool),
                    ("budget_hit", ctypes.c_bool), ("lower_bound", ctypes.c_double),
                    ("gap", ctypes.c_double)]  # fmt: skip

    motor, config, decision = Motor(), Config(), Decision()
    ctrl = (ctypes.c_uint64 * (size // 8))()
    assert so.pmsm_fcs_motor_paper(ctypes.byref(motor)) == 0
    assert so.pmsm_fcs_config_default(ctypes.byref(config)) == 0
    assert config.size == ctypes.sizeof(Config)
    config.strategy, config.horizon = 1, 3  # full-3
    assert so.pmsm_fcs_controller_init(ctrl, ctypes.byref(motor), ctypes.byref(config), None) == 0
    m = Measurement(0.0, 0.0, 0.0, 0.0, 0.0, 5.0, 0)
    assert so.pmsm_fcs_decide(ctrl, ctypes.byref(m), ctypes.byref(decision)) == 0
    want = pf.Controller(PAPER, strategy="full", horizon=3).decide(0.0, 0.0, 0.0, 0.0, 0.0, 5.0, 0)
    assert decision.state == want.state and decision.cost == want.cost
    assert tuple(decision.evaluations)[:3] == want.evaluations == (8, 64, 512)
    assert tuple(decision.evaluations)[3:] == (0,) * 7
    # Sphere decoding with the l2 cost, warm-started from its own previous sequence.
    config.strategy, config.horizon, config.cost, config.node_budget = 4, 8, 1, 500
    assert so.pmsm_fcs_controller_init(ctrl, ctypes.byref(motor), ctypes.byref(config), None) == 0
    py = pf.Controller(PAPER, strategy="sphere", horizon=8, cost="l2", node_budget=500)
    so.pmsm_fcs_decide_warm.argtypes = [ctypes.c_void_p, ctypes.c_void_p,
                                        ctypes.POINTER(ctypes.c_uint8), ctypes.c_size_t,
                                        ctypes.c_void_p]  # fmt: skip
    last = None
    for k in range(40):
        s = (0.3 * k, 2.0 - 0.1 * k, 0.2 * k, 400.0, 0.0, 4.0, 0 if last is None else last.state)
        m = Measurement(*s)
        if last is None:
            rc = so.pmsm_fcs_decide_warm(ctrl, ctypes.byref(m), None, 0, ctypes.byref(decision))
            last = py.decide(*s)
        else:
            prev = (ctypes.c_uint8 * len(last.sequence))(*last.sequence)
            rc = so.pmsm_fcs_decide_warm(ctrl, ctypes.byref(m), prev, len(last.sequence),
                                         ctypes.byref(decision))  # fmt: skip
            last = py.decide(*s, previous=last.sequence)
        assert rc == 0
        got = (decision.state, decision.cost, tuple(decision.evaluations)[:8],
               tuple(decision.sequence)[: decision.sequence_len], decision.budget_hit)  # fmt: skip
        assert got == (last.state, last.cost, last.evaluations, last.sequence, last.budget_hit)


def test_bench_reports_the_c_call_beside_the_python_call(tmp_path, capsys):
    import json

    from pmsm_fcs import cli

    path = tmp_path / "bench.json"
    names = ["single", "im-2", "bnb-3", "bnb-3-l2", "sphere-5-l2", "sphere-10"]
    argv = ["bench", "--quick", "--decisions", "2000", "--capi", "--json", str(path),
            "--strategies", *names]  # fmt: skip
    assert cli.main(argv) == 0
    doc = json.loads(path.read_text())
    rows = doc["capi"]["strategies"]
    assert [r["name"] for r in rows] == names
    for r, core in zip(rows, doc["strategies"]):
        assert r["decisions"] == 2000 and r["warmup"] >= 1000
        assert 0 < r["batch_mean_ns"] and 0 <= r["p50_ns"] <= r["p99_9_ns"] <= r["max_ns"]
        assert r["clock_overhead_ns"] >= 0
        # The same decisions in the same order as the in-core column (sphere decoding
        # warm-started the same way): the same counts, level by level, and budget hits.
        ev = core["core"]["evaluations"]
        assert r["evaluations_per_level_mean"] == ev["per_level_mean"], r["name"]
        assert r["evaluations_total_mean"] == ev["total_mean"], r["name"]
        assert r["budget_hits"] == ev["budget_hits"], r["name"]
    # The fixed-count strategies evaluate what they must, counted in C from the decisions.
    assert rows[0]["evaluations_total_mean"] == 8
    assert rows[1]["evaluations_total_mean"] == 24
    assert rows[2]["evaluations_total_mean"] > 8
    table = capsys.readouterr().out
    assert "one call from C through the C API" in table
    # The C API's rows, up to the naive C baseline's section (tests/test_naive_c.py).
    section, naive = table.split("through the C API")[1].split("naive C baseline")
    naive = naive.split("like for like")[0]  # the rows timed alike follow (test_naive_c)
    assert [line.split()[0] for line in section.splitlines()
            if line.startswith(("single", "im-", "bnb-", "sphere-"))] == names  # fmt: skip
    assert [line.split()[0] for line in naive.splitlines()
            if line.startswith(("single", "im-", "bnb-", "sphere-"))] == names  # fmt: skip


def test_bench_capi_section_formats():
    doc = {
        "strategies": [{"name": "single", "core": {"batch_mean_ns": 40.0, "p50_ns": 60.0},
                        "python": {"batch_mean_ns": 130.0, "p50_ns": 140.0}}],
        "capi": {"strategies": [{"name": "single", "decisions": 10, "batch_mean_ns": 50.0,
                                 "mean_ns": 70.0, "p50_ns": 69.0, "p99_ns": 100.0,
                                 "p99_9_ns": 200.0, "clock_overhead_ns": 18.0}]},
    }  # fmt: skip
    text = bench_capi.format_section(doc)
    row = [line for line in text.splitlines() if line.startswith("single")][0].split()
    assert row == ["single", "69", "100", "200", "50", "60", "40", "140", "130", "9", "71"]


def test_bench_capi_outside_a_source_checkout_says_why(monkeypatch, tmp_path):
    # An installed wheel has no rust/capi: --capi must say so, not fail obscurely.
    fake = tmp_path / "site-packages" / "pmsm_fcs" / "bench" / "cbuild.py"
    monkeypatch.setattr(cbuild, "__file__", str(fake))
    with pytest.raises(pf.ParameterError, match="--capi is not available: it needs a source"):
        bench_capi.source_root()
    monkeypatch.undo()
    monkeypatch.setenv("CC", "no-such-compiler-anywhere")
    with pytest.raises(pf.ParameterError, match="'cc' is not on PATH"):
        bench_capi._tool("cc")
