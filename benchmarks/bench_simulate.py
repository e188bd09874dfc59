"""Benchmark: symdesign's exact hybrid simulator vs. solve_ivp with events vs. python-control.

Run from the repository root::

    .venv/bin/python benchmarks/bench_simulate.py [--repeat N] [--duration S]
                                                  [--pc-time-limit S] [--blas-threads K]
                                                  [--json FILE]

What is measured, for the thesis velocity loop (``examples/velocity_settling.toml``) and
position loop (``examples/position_settling.toml``), step reference, without and with
the step disturbance, continuous inner loop (see benchmarks/README.md for every row):

1. *symdesign* -- ``symdesign.sim.exact.simulate(cfg, controller, Scenario(...))`` with the
   generated ``Controller`` of the configuration: the exact (matrix-exponential) hybrid
   stick-slip solution with located mode switches.  It is the reference of every
   accuracy column.
2. *solve_ivp* -- the same hybrid model written out here for ``scipy.integrate.solve_ivp``:
   modes slip+/slip-/stick, terminal events ``v = 0`` while slipping and
   ``|u + d| = Fc`` while sticking, the same generated ``Controller``'s ``outer_step``
   at every ``kT`` with zero-order hold; every sampling interval is integrated
   separately and the integration restarts at every event.  RK45 at a tight
   (rtol=1e-10, atol=1e-12) and a default-ish (rtol=1e-6, atol=1e-6) tolerance, and
   DOP853 at the tight one.
3. *python-control* -- ``control.input_output_response`` on a ``control.nlsys`` of the
   plant with the continuous inner loop and ``Fc np.sign(v)`` friction (the
   discontinuous model: it has no sticking mode), called once per sampling interval
   with the held command (python-control 0.10.2 cannot interconnect a continuous and a
   ``dt = T`` system: "incompatible timebases").  Each run is a fresh subprocess with a
   time limit on its simulation loop; a run that does not finish is reported as such.

Speed is simulated seconds per wall second (``time.perf_counter``), the median over
repetitions, one warm-up excluded.  Accuracy is ``max_k |y_k - y_k(symdesign)| /
max_k |y_k(symdesign)|`` on the sampled outputs ``y(kT)``, and the same against the
tight RK45 solution, so the two references can be judged against each other.
Nothing here asserts anything about times: numbers vary by machine.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import cpu_model  # noqa: E402  (benchmarks/machine.py; run as a script)

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
LOOPS = {
    "velocity": ROOT / "examples" / "velocity_settling.toml",
    "position": ROOT / "examples" / "position_settling.toml",
}
DISTURBANCES = ("none", "step")
#: Environment variables that set the BLAS/OpenMP thread pools (read at numpy/scipy import).
BLAS_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
TIGHT = (1e-10, 1e-12)
LOOSE = (1e-6, 1e-6)
#: (row key, solve_ivp method, (rtol, atol))
SOLVE_IVP_ROWS = (
    ("solve_ivp RK45 rtol=1e-10 atol=1e-12", "RK45", TIGHT),
    ("solve_ivp RK45 rtol=1e-6 atol=1e-6", "RK45", LOOSE),
    ("solve_ivp DOP853 rtol=1e-10 atol=1e-12", "DOP853", TIGHT),
)
REFERENCE_ROW = "solve_ivp RK45 rtol=1e-10 atol=1e-12"
SYM_ROW = "symdesign simulate() [exact; resolution 40]"
SYM_COARSE_ROW = "symdesign simulate() [exact; resolution 20]"
#: Guard against an event loop that makes no progress (never reached in these runs).
MAX_EVENTS_PER_INTERVAL = 1000


# ======================================================================= the closed loop
# The plant J q'' = u + d - Fc sgn(v) - Fv v with the thesis's continuous inner loop
# w' = Pv (rv - v), u = w - K1 v [- K2 q], rv = c (velocity) or Pp (c - q) (position),
# and d the step disturbance (constant from t = 0).  State x = (q, v, w).

def loop_parameters(cfg, ctl, disturbance: str) -> dict:
    """The numbers the hand-written loops need, read off ``cfg`` and the generated controller."""
    from symdesign.sim.exact import STEP_DISTURBANCE
    position = cfg.design.loop == "position"
    return {
        "J": cfg.plant.J, "Fc": cfg.plant.Fc, "Fv": cfg.plant.Fv,
        "K1": float(ctl.K_0), "K2": float(ctl.K_1) if position else 0.0,
        "Pv": float(ctl.Pv), "Pp": float(ctl.Pp) if position else 0.0,
        "position": position, "d": STEP_DISTURBANCE if disturbance == "step" else 0.0,
        "T": cfg.design.sample_time,
    }


def _samples(T: float, duration: float) -> int:
    return int(math.floor(duration / T + 1e-9))          # as symdesign.sim.exact does


def solve_ivp_loop(cfg, ctl, disturbance: str, duration: float, method: str, rtol: float,
                   atol: float) -> dict:
    """The hybrid stick-slip loop integrated with ``solve_ivp``, restarting at events.

    Returns the sampled outputs ``yk`` (one per ``kT``, ``k = 0..n``), the number of
    friction-mode switches and the number of right-hand-side evaluations.
    """
    import numpy as np
    from scipy.integrate import solve_ivp

    from symdesign.sim.exact import reference_function
    p = loop_parameters(cfg, ctl, disturbance)
    J, Fc, Fv, K1, K2, Pv, Pp, d, T = (p[k] for k in ("J", "Fc", "Fv", "K1", "K2", "Pv", "Pp",
                                                      "d", "T"))
    position = p["position"]
    iy = 0 if position else 1
    r_of = reference_function(cfg)
    n = _samples(T, duration)

    def force(x):                                        # u + d
        return x[2] - K1 * x[1] - K2 * x[0] + d

    def at_rest(x) -> int:
        F = force(x)
        if abs(F) <= Fc:
            return 0
        return 1 if F > 0 else -1

    def rhs_of(mode: int, c: float):
        if mode == 0:                                    # stick: q, v frozen (v = 0)
            if position:
                return lambda t, x: [0.0, 0.0, Pv * Pp * (c - x[0])]
            return lambda t, x: [0.0, 0.0, Pv * c]
        if position:
            return lambda t, x: [x[1], (force(x) - mode * Fc - Fv * x[1]) / J,
                                 Pv * (Pp * (c - x[0]) - x[1])]
        return lambda t, x: [x[1], (force(x) - mode * Fc - Fv * x[1]) / J, Pv * (c - x[1])]

    def stick_events():
        def hi(t, x):
            return force(x) - Fc
        hi.terminal, hi.direction = True, 1
        def lo(t, x):
            return force(x) + Fc
        lo.terminal, lo.direction = True, -1
        return [hi, lo]

    def slip_event(mode: int, t_start: float, from_rest: bool):
        # A slip phase that starts at rest (v = 0, |u + d| = Fc) has v(t_start) = 0 as a
        # root: locate v / (t - t_start) instead, so the start is not found again (what
        # symdesign's root finder does with f(s)/s).
        if from_rest:
            def g(t, x):
                dt = t - t_start
                return float(mode) if dt <= 0.0 else x[1] / dt
        else:
            def g(t, x):
                return x[1]
        g.terminal, g.direction = True, -mode
        return [g]

    x = np.zeros(3)
    mode = 0
    ctl.reset()
    yk, events, nfev = [], 0, 0
    for k in range(n + 1):
        t0 = k * T
        y = float(x[iy])
        yk.append(y)
        if k == n:
            break
        c = float(ctl.outer_step(r_of(t0), y))
        if mode == 0:                                    # the force may break it loose
            new = at_rest(x)
            if new != mode:
                events += 1
                mode = new
        t, t1 = t0, t0 + T
        from_rest = mode != 0 and x[1] == 0.0
        switches = 0
        while t1 - t > 1e-12 * T:
            evs = stick_events() if mode == 0 else slip_event(mode, t, from_rest)
            sol = solve_ivp(rhs_of(mode, c), (t, t1), x, method=method, rtol=rtol, atol=atol,
                            events=evs)
            nfev += sol.nfev
            x = np.array(sol.y[:, -1], dtype=float)
            if sol.status != 1:                          # reached t1
                break
            t = float(sol.t[-1])
            x[1] = 0.0
            mode = (1 if force(x) > 0 else -1) if mode == 0 else at_rest(x)
            from_rest = True
            events += 1
            switches += 1
            if switches > MAX_EVENTS_PER_INTERVAL:
                raise RuntimeError(f"more than {MAX_EVENTS_PER_INTERVAL} events in sample {k}")
    return {"yk": yk, "events": events, "nfev": nfev}


def python_control_system(p: dict):
    """``control.nlsys`` of the plant with ``Fc sign(v)`` friction and the continuous inner loop."""
    import control as ct
    import numpy as np
    J, Fc, Fv, K1, K2, Pv, Pp, d = (p[k] for k in ("J", "Fc", "Fv", "K1", "K2", "Pv", "Pp", "d"))
    position = p["position"]

    def updfcn(t, x, u, params):
        q, v, w = x
        c = u[0]
        rv = Pp * (c - q) if position else c
        F = w - K1 * v - K2 * q + d
        return np.array([v, (F - Fc * np.sign(v) - Fv * v) / J, Pv * (rv - v)])

    def outfcn(t, x, u, params):
        return np.array([x[0] if position else x[1]])

    return ct.nlsys(updfcn, outfcn, inputs=["c"], outputs=["y"], states=["q", "v", "w"],
                    name="plant_with_inner_loop")


# =============================================================================== worker
# ``--worker CONFIG DISTURBANCE DURATION RTOL ATOL LIMIT``: python-control in a fresh
# process.  Prints one JSON line per completed sample interval, then a final one.

class _TimeLimit(Exception):
    pass


def _worker(config: str, disturbance: str, duration: float, rtol: float, atol: float,
            limit: float) -> None:
    import control as ct
    import numpy as np

    from symdesign import load_config
    from symdesign.sim.exact import reference_function
    from symdesign.sim.loader import generated_controller
    cfg = load_config(config)
    ctl = generated_controller(cfg)
    p = loop_parameters(cfg, ctl, disturbance)
    T = p["T"]
    iy = 0 if p["position"] else 1
    r_of = reference_function(cfg)
    n = _samples(T, duration)
    kw = {"solve_ivp_kwargs": {"rtol": rtol, "atol": atol}, "solve_ivp_method": "RK45"}
    # Warm-up (untimed): one call on a moving state, so first-call costs are excluded.
    ct.input_output_response(python_control_system(p), [0.0, 1e-3], 0.0, [0.0, 1.0, 0.0], **kw)

    def alarm(signum, frame):
        raise _TimeLimit
    signal.signal(signal.SIGALRM, alarm)
    yk = []
    t_start = time.perf_counter()
    signal.setitimer(signal.ITIMER_REAL, limit)
    finished = False
    try:
        sys_ = python_control_system(p)
        ctl.reset()
        x = np.zeros(3)
        for k in range(n + 1):
            y = float(x[iy])
            yk.append(y)
            print(json.dumps({"k": k, "wall": time.perf_counter() - t_start}), flush=True)
            if k == n:
                break
            c = float(ctl.outer_step(r_of(k * T), y))
            resp = ct.input_output_response(sys_, [k * T, (k + 1) * T], c, x, **kw)
            x = np.array(resp.states[:, -1], dtype=float)
        finished = True
    except _TimeLimit:
        pass
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
    wall = time.perf_counter() - t_start
    print(json.dumps({"final": True, "finished": finished, "wall": wall, "yk": yk,
                      "n": n}), flush=True)


def run_python_control(config: Path, disturbance: str, duration: float, limit: float,
                       env: dict) -> dict:
    """One python-control run in a subprocess (its simulation loop limited to ``limit`` s)."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", str(config), disturbance,
           repr(duration), repr(LOOSE[0]), repr(LOOSE[1]), repr(limit)]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT,
                             timeout=limit + 120, check=False)
        stdout, stderr, rc = out.stdout, out.stderr, out.returncode
    except subprocess.TimeoutExpired as exc:             # the safety net, not the limit
        stdout = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        stdout, stderr, rc = stdout, "killed by the safety timeout", None
    lines = [json.loads(s) for s in stdout.splitlines() if s.startswith("{")]
    final = next((r for r in lines if r.get("final")), None)
    if final is None:
        return {"finished": False, "error": (stderr.strip().splitlines() or ["no output"])[-1],
                "rc": rc, "yk": [], "wall": None, "progress": lines}
    final["progress_last"] = lines[-2] if len(lines) > 1 else None
    return final


# ============================================================================== timing
def _accuracy(y, ref) -> float | None:
    import numpy as np
    y = np.asarray(y, dtype=float)
    ref = np.asarray(ref, dtype=float)
    m = min(len(y), len(ref))
    if m == 0:
        return None
    return float(np.abs(y[:m] - ref[:m]).max() / np.abs(ref).max())


def _stick_per_interval(tr, sticks_at_start: bool) -> list[float]:
    """Seconds in friction mode stick within each interval ``[kT, (k+1)T]``, from the
    trajectory's located events (the simulator starts at rest, in stick, when ``Fc > 0``)."""
    T, end = tr.T, float(tr.tk[-1])
    bounds, mode, t_prev = [], 0 if sticks_at_start else 1, 0.0
    for t_ev, _old, new in tr.events:
        bounds.append((t_prev, float(t_ev), mode))
        t_prev, mode = float(t_ev), new
    bounds.append((t_prev, end, mode))
    out = []
    for k in range(len(tr.tk) - 1):
        a, b = k * T, (k + 1) * T
        out.append(sum(max(0.0, min(b, t1) - max(a, t0)) for t0, t1, m in bounds if m == 0))
    return out


def bench_scenario(loop: str, disturbance: str, duration: float, repeat: int) -> dict:
    """symdesign and the solve_ivp rows, interleaved in every repetition."""
    from symdesign import load_config
    from symdesign.sim.exact import Scenario, simulate
    from symdesign.sim.loader import generated_controller
    from symdesign.sim.metrics import stick_time
    from symdesign.studies.cases import CASES
    cfg = load_config(LOOPS[loop])
    ctl = generated_controller(cfg)
    case = next((n for n, (f, c) in CASES.items()
                 if (f, c) == (cfg.design.friction, cfg.design.controller)), None)
    scen = Scenario(disturbance=disturbance, duration=duration, inner="continuous")
    scen20 = Scenario(disturbance=disturbance, duration=duration, inner="continuous",
                      resolution=20)
    wall = {SYM_ROW: [], SYM_COARSE_ROW: [], **{key: [] for key, _, _ in SOLVE_IVP_ROWS}}
    out: dict = {}
    for rep in range(repeat + 1):                        # rep 0 is the warm-up
        t = time.perf_counter()
        tr = simulate(cfg, ctl, scen)
        dt = time.perf_counter() - t
        if rep:
            wall[SYM_ROW].append(dt)
        out[SYM_ROW] = {"yk": tr.yk.tolist(), "events": len(tr.events),
                        "simulated": tr.info["duration"], "stick_time": stick_time(tr),
                        "stick_per_interval": _stick_per_interval(tr, cfg.plant.Fc > 0)}
        t = time.perf_counter()
        tr20 = simulate(cfg, ctl, scen20)
        dt = time.perf_counter() - t
        if rep:
            wall[SYM_COARSE_ROW].append(dt)
        out[SYM_COARSE_ROW] = {"yk": tr20.yk.tolist(), "events": len(tr20.events),
                               "simulated": tr20.info["duration"]}
        for key, method, (rtol, atol) in SOLVE_IVP_ROWS:
            t = time.perf_counter()
            res = solve_ivp_loop(cfg, ctl, disturbance, duration, method, rtol, atol)
            dt = time.perf_counter() - t
            if rep:
                wall[key].append(dt)
            res["simulated"] = _samples(cfg.design.sample_time, duration) * cfg.design.sample_time
            out[key] = res
    for key, samples in wall.items():
        out[key]["wall"] = samples
        out[key]["n"] = len(samples)
        out[key]["median"] = statistics.median(samples)
        out[key]["rate"] = out[key]["simulated"] / out[key]["median"]
    return {"loop": loop, "disturbance": disturbance, "config": str(LOOPS[loop].relative_to(ROOT)),
            "case": case, "controller": cfg.design.controller, "friction": cfg.design.friction,
            "T": cfg.design.sample_time, "rows": out}


# ========================================================================== targets
# The exact simulator against an event-located solve_ivp DOP853 (rtol 1e-10) formulation
# of the same hybrid loop, held here: both loops, continuous and digital inner loops, and
# the fast velocity loop (T = 2 ms, sinusoid, stick-slip at every reversal); and the whole
# process ``symdesign simulate CFG --duration 60 --trace F.csv`` on the fast loop.

FAST = ROOT / "benchmarks" / "fast_velocity.toml"
#: (name, configuration); simulated seconds per inner-loop kind in TARGET_DURATION.
TARGET_CASES = (
    ("velocity", LOOPS["velocity"]),
    ("position", LOOPS["position"]),
    ("fast velocity", FAST),
)
TARGET_DURATION = {"continuous": 10.0, "digital": 2.0}
#: The warm-up run of each row (imports, caches) simulates this long.
WARMUP_DURATION = 0.1
TARGET_ROW = "solve_ivp DOP853 rtol=1e-10 atol=1e-12"


def solve_ivp_hybrid(cfg, ctl, inner: str, duration: float, method: str = "DOP853",
                     rtol: float = 1e-10, atol: float = 1e-12) -> dict:
    """The hybrid stick-slip loop for ``solve_ivp`` with events, no disturbance, with the
    continuous inner loop (state ``q, v, w``) or the controller's digital ``inner_step``
    held over ``Ti`` (state ``q, v``); the integration restarts at every event and at every
    step of the held signals.  Returns the sampled outputs and the number of events."""
    import numpy as np
    from scipy.integrate import solve_ivp

    from symdesign.sim.exact import reference_function
    p = loop_parameters(cfg, ctl, "none")
    J, Fc, Fv, K1, K2, Pv, Pp, T = (p[k] for k in ("J", "Fc", "Fv", "K1", "K2", "Pv", "Pp", "T"))
    position = p["position"]
    digital = inner == "digital"
    ratio = cfg.design.inner_ratio
    h = T / ratio if digital else T
    steps = ratio if digital else 1
    r_of = reference_function(cfg)
    n = _samples(T, duration)
    held = [0.0, 0.0]                                    # c, u

    def force(x):
        return held[1] if digital else x[2] - K1 * x[1] - K2 * x[0]

    def rhs(mode):
        def f(t, x):
            c = held[0]
            rv = Pp * (c - x[0]) if position else c
            v = 0.0 if mode == 0 else x[1]
            dw = [] if digital else [Pv * (rv - v)]
            if mode == 0:
                return [0.0, 0.0, *dw]
            return [x[1], (force(x) - mode * Fc - Fv * x[1]) / J, *dw]
        return f

    def at_rest(x) -> int:
        F = force(x)
        if abs(F) <= Fc:
            return 0
        return 1 if F > 0 else -1

    def event_functions(mode, t_start, order):
        if mode == 0:
            def hi(t, x):
                return force(x) - Fc
            def lo(t, x):
                return force(x) + Fc
            hi.terminal, hi.direction = True, 1
            lo.terminal, lo.direction = True, -1
            return [hi, lo]
        def g(t, x):                                     # v, the zero it starts at divided out
            s = t - t_start
            if order and s <= 0.0:
                return float(mode)
            return x[1] / s**order if order else x[1]
        g.terminal, g.direction = True, -mode
        return [g]

    x = np.zeros(2 if digital else 3)
    mode, events, yk = 0, 0, []
    ctl.reset()
    for k in range(n + 1):
        t = k * T
        y = float(x[0] if position else x[1])
        yk.append(y)
        held[0] = float(ctl.outer_step(r_of(t), y))
        if k == n:
            break
        for i in range(steps):
            t0 = t + i * h
            if digital:
                held[1] = float(ctl.inner_step(held[0], float(x[0]), float(x[1])))
            order = 0
            if mode == 0:
                new = at_rest(x)
                if new != mode:
                    events += 1
                    mode, order = new, 1
            s, t1, switches = t0, t0 + h, 0
            while t1 - s > 1e-12 * T:
                sol = solve_ivp(rhs(mode), (s, t1), x, method=method, rtol=rtol, atol=atol,
                                events=event_functions(mode, s, order))
                x = np.array(sol.y[:, -1])
                if sol.status != 1:
                    break
                s = float(sol.t[-1])
                x[1] = 0.0
                if mode == 0:
                    mode, order = (1 if force(x) > 0 else -1), 2
                else:
                    mode = at_rest(x)
                    order = 0 if mode == 0 else 1
                events += 1
                switches += 1
                if switches > MAX_EVENTS_PER_INTERVAL:
                    raise RuntimeError(f"more than {MAX_EVENTS_PER_INTERVAL} events in sample {k}")
    return {"yk": yk, "events": events}


def bench_targets(repeat: int, process_repeat: int, process_duration: float) -> dict:
    """The target rows: simulated seconds per wall second of symdesign and of the
    DOP853 formulation, interleaved, and the whole ``symdesign simulate`` process."""
    from symdesign import load_config
    from symdesign.sim.exact import Scenario, simulate
    from symdesign.sim.loader import generated_controller
    rows = []
    for name, path in TARGET_CASES:
        cfg = load_config(path)
        ctl = generated_controller(cfg)
        for inner in ("continuous", "digital"):
            wall_sym, wall_ivp = [], []
            for rep in range(repeat + 1):                # rep 0 is a short warm-up
                duration = TARGET_DURATION[inner] if rep else WARMUP_DURATION
                sc = Scenario(duration=duration, inner=inner)
                t = time.perf_counter()
                tr = simulate(cfg, ctl, sc)
                dt_sym = time.perf_counter() - t
                t = time.perf_counter()
                ref = solve_ivp_hybrid(cfg, generated_controller(cfg), inner, duration)
                dt_ivp = time.perf_counter() - t
                if rep:
                    wall_sym.append(dt_sym)
                    wall_ivp.append(dt_ivp)
            simulated = tr.info["duration"]
            rows.append({"case": name, "config": str(Path(path).relative_to(ROOT)), "inner": inner,
                         "simulated": simulated, "symdesign": statistics.median(wall_sym),
                         "solve_ivp": statistics.median(wall_ivp), "events": len(tr.events),
                         "events_ivp": ref["events"], "dy": _accuracy(tr.yk.tolist(), ref["yk"])})
            print(f"  {name}, {inner}: done", file=sys.stderr)
    # The whole process on the fast loop, against the formulation in process.
    exe = Path(sys.executable).with_name("symdesign")
    with tempfile.TemporaryDirectory(prefix="symdesign-bench-trace-") as tmp:
        trace = Path(tmp) / "F.csv"
        cmd = [str(exe), "simulate", str(FAST), "--duration", f"{process_duration:g}",
               "--trace", str(trace)]
        walls = []
        for rep in range(process_repeat + 1):            # rep 0 fills the generated-code cache
            t = time.perf_counter()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            if rep:
                walls.append(time.perf_counter() - t)
        lines = len(trace.read_text().splitlines()) - 1
    cfg = load_config(FAST)
    t = time.perf_counter()
    solve_ivp_hybrid(cfg, generated_controller(cfg), "continuous", process_duration)
    ivp = time.perf_counter() - t
    process = {"command": " ".join(["symdesign", "simulate", str(FAST.relative_to(ROOT)),
                                    "--duration", f"{process_duration:g}", "--trace", "F.csv"]),
               "wall": statistics.median(walls), "runs": walls, "trace_rows": lines,
               "solve_ivp": ivp, "duration": process_duration}
    return {"rows": rows, "process": process}


def report_targets(results: dict, argv: list[str]) -> str:
    m = results["machine"]
    tg = results["targets"]
    lines = ["symdesign benchmark: exact simulator stepping by samples vs an event-located "
             "solve_ivp DOP853 (rtol 1e-10, atol 1e-12) formulation",
             f"date: {results['date']}",
             "command: " + " ".join([".venv/bin/python", "benchmarks/bench_simulate.py", *argv]),
             (f"machine: Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}; "
              f"{m['platform']}; CPU: {m['cpu']}; nproc {m['nproc']}"),
             "BLAS threads: " + results["blas"],
             f"load average before / after: {results['load_before']} / {results['load_after']}",
             "NOTE: wall times on a shared machine; compare the ratios, measured side by side.", "",
             f"{'case':<14} {'inner':<10} {'sim s':>5} {'symdesign sim s/s':>17} "
             f"{'DOP853 sim s/s':>14} {'ratio':>7} {'dy':>8} {'events':>11}"]
    for r in tg["rows"]:
        a, b = r["simulated"] / r["symdesign"], r["simulated"] / r["solve_ivp"]
        lines.append(f"{r['case']:<14} {r['inner']:<10} {r['simulated']:>5g} {a:>17.3g} {b:>14.3g} "
                     f"{a / b:>6.1f}x {_g(r['dy'], '.1e'):>8} {r['events']:>5}/{r['events_ivp']:<5}")
    pr = tg["process"]
    lines += ["", f"whole process: {pr['command']} ({pr['trace_rows']} trace rows; cache warm)",
              f"  process wall {pr['wall']:.3g} s (median of {len(pr['runs'])}); DOP853 formulation "
              f"in process for {pr['duration']:g} s: {pr['solve_ivp']:.3g} s; ratio "
              f"{pr['solve_ivp'] / pr['wall']:.1f}x",
              "", "'sim s/s' = simulated seconds per wall second (median); 'ratio' = symdesign's "
              "rate / DOP853's; 'dy' = max_k |y_k - y_k(DOP853)| / max_k |y_k(DOP853)|; "
              "'events' = friction-mode switches, symdesign / DOP853."]
    return "\n".join(lines)


# ============================================================================ report
def machine_info() -> dict:
    import control
    import numpy
    import scipy
    import sympy
    cpu = cpu_model()
    return {"python": platform.python_version(), "numpy": numpy.__version__,
            "scipy": scipy.__version__, "control": control.__version__,
            "sympy": sympy.__version__, "platform": platform.platform(), "cpu": cpu,
            "nproc": os.cpu_count()}


def _loadavg() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except (AttributeError, OSError):
        return "unknown"


def _g(x: float | None, fmt: str = ".3g") -> str:
    return "-" if x is None else format(x, fmt)


def report(results: dict, args, argv: list[str]) -> str:
    m = results["machine"]
    lim = args.pc_time_limit
    lines = ["symdesign benchmark: exact hybrid simulator vs solve_ivp with events vs python-control",
             f"date: {results['date']}",
             "command: " + " ".join([".venv/bin/python", "benchmarks/bench_simulate.py", *argv]),
             (f"machine: Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, "
              f"control {m['control']}, sympy {m['sympy']}"),
             f"         {m['platform']}; CPU: {m['cpu']}; nproc {m['nproc']}",
             (f"runs: {args.duration:g} s simulated, step reference, continuous inner loop; "
              f"symdesign and solve_ivp {args.repeat} repetitions each (interleaved, medians, "
              "one warm-up excluded); python-control 1 run per scenario in a fresh process, "
              f"simulation loop limited to {lim:g} s wall"),
             "BLAS threads: " + results["blas"],
             f"load average before / after: {results['load_before']} / {results['load_after']}",
             "NOTE: wall times; numbers vary by machine, load and library versions. "
             "Compare ratios, not absolute times.", ""]
    head = (f"{'method':<50} {'n':>2} {'sim s / wall s':>22} {'x symdesign':>11} "
            f"{'dy vs symdesign':>15} {'dy vs RK45 tight':>16} {'events':>6}")
    for sc in results["scenarios"]:
        rows = sc["rows"]
        ref = rows[SYM_ROW]["yk"]
        tight = rows[REFERENCE_ROW]["yk"]
        base = rows[SYM_ROW]["rate"]
        dist = "step disturbance d = -1" if sc["disturbance"] == "step" else "no disturbance"
        case = f"case {sc['case']}: " if sc["case"] else ""
        lines.append(f"== {sc['loop']} loop ({sc['config']}; {case}{sc['friction']} design model, "
                     f"{sc['controller']}), step reference, {dist} ==")
        lines.append(head)
        for key in (SYM_ROW, SYM_COARSE_ROW, *(k for k, _, _ in SOLVE_IVP_ROWS)):
            r = rows[key]
            lines.append(f"{key:<50} {r['n']:>2} {r['rate']:>22.3g} {r['rate'] / base:>11.3g} "
                         f"{_g(_accuracy(r['yk'], ref), '.1e'):>15} "
                         f"{_g(_accuracy(r['yk'], tight), '.1e'):>16} {r['events']:>6}")
        pc = rows["python-control"]
        key = "python-control input_output_response [sign(v)]"
        if pc.get("finished"):
            rate = pc["simulated"] / pc["wall"]
            lines.append(f"{key:<50} {1:>2} {rate:>22.3g} {rate / base:>11.3g} "
                         f"{_g(_accuracy(pc['yk'], ref), '.1e'):>15} "
                         f"{_g(_accuracy(pc['yk'], tight), '.1e'):>16} {'-':>6}")
        else:
            msg = f"did not finish in {lim:g} s" if "error" not in pc else "failed"
            lines.append(f"{key:<50} {1:>2} {msg:>22} {'-':>11} {'-':>15} {'-':>16} {'-':>6}")
            if "error" in pc:
                lines.append(f"  python-control: {pc['error']}")
            else:
                done = max(len(pc["yk"]) - 1, 0)
                last = pc.get("progress_last") or {}
                at = f" in its first {last['wall']:.3g} s" if "wall" in last else ""
                T = sc["T"]
                lines.append(f"  python-control completed {done} of {pc['n']} sample intervals "
                             f"(to t = {done * T:.3g} s){at}, and was still integrating "
                             f"[{done * T:.3g}, {(done + 1) * T:.3g}] s when the "
                             f"{lim:g} s limit hit")
                stuck = rows[SYM_ROW]["stick_per_interval"]
                if done < len(stuck):
                    lines.append(f"  in symdesign's solution the body sticks for "
                                 f"{stuck[done] * 1e3:.3g} ms of that {T * 1e3:g} ms interval")
                lines.append(f"  on the {len(pc['yk'])} samples it reached: dy vs symdesign "
                             f"{_g(_accuracy(pc['yk'], ref), '.1e')}, vs RK45 tight "
                             f"{_g(_accuracy(pc['yk'], tight), '.1e')}")
        lines.append(f"  sampled outputs compared: {len(ref)} (k = 0..{len(ref) - 1}); "
                     f"max|y_k| (symdesign) = {max(abs(v) for v in ref):.6g}; symdesign: "
                     f"friction-mode switches {rows[SYM_ROW]['events']}, stick time "
                     f"{rows[SYM_ROW]['stick_time']:.4g} s of {rows[SYM_ROW]['simulated']:g} s")
        lines.append("")
    lines.append("'sim s / wall s' = simulated seconds / median wall seconds of one run; "
                 "'x symdesign' = that rate / symdesign's (resolution 40) rate, > 1 faster than "
                 "symdesign.")
    lines.append("'dy vs X' = max_k |y(kT) - y_X(kT)| / max_k |y_X(kT)| on the sampled outputs; "
                 "'events' = friction-mode switches (python-control's sign(v) model has none to "
                 "count).")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--worker"]:
        config, dist, duration, rtol, atol, limit = argv[1:7]
        _worker(config, dist, float(duration), float(rtol), float(atol), float(limit))
        return 0
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=7,
                   help="repetitions of the symdesign and solve_ivp runs (default 7)")
    p.add_argument("--duration", type=float, default=1.0, help="simulated seconds (default 1)")
    p.add_argument("--pc-time-limit", type=float, default=60.0,
                   help="wall-time limit of each python-control run, seconds (default 60)")
    p.add_argument("--blas-threads", type=int, default=1,
                   help="pin OPENBLAS/OMP/MKL threads (default 1; 0 leaves the environment)")
    p.add_argument("--json", default=None, help="also write raw results as JSON")
    p.add_argument("--targets", action="store_true",
                   help="only the target comparison: symdesign against the DOP853 formulation on "
                        "both loops, continuous and digital inner loops, the fast velocity loop and "
                        "the whole simulate process")
    p.add_argument("--process-duration", type=float, default=60.0,
                   help="simulated seconds of the whole-process run (default 60)")
    p.add_argument("--process-repeat", type=int, default=3,
                   help="timed whole-process runs (default 3)")
    args = p.parse_args(argv)
    if args.repeat < 1 or not args.duration > 0 or not args.pc_time_limit > 0:
        p.error("--repeat must be >= 1, --duration and --pc-time-limit > 0")
    if args.blas_threads > 0:
        for var in BLAS_VARS:
            os.environ[var] = str(args.blas_threads)
    blas = ", ".join(f"{v}={os.environ.get(v, 'unset')}" for v in BLAS_VARS)

    with tempfile.TemporaryDirectory(prefix="symdesign-bench-simulate-") as cache:
        # Generated controllers and derivations go to a fresh cache, deleted afterwards.
        os.environ["SYMDESIGN_CACHE_DIR"] = cache
        env = dict(os.environ)
        results = {"date": _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat(),
                   "machine": machine_info(), "blas": blas, "load_before": _loadavg(),
                   "scenarios": []}
        if args.targets:
            print("timing the targets: symdesign, solve_ivp DOP853 ...", file=sys.stderr)
            results["targets"] = bench_targets(args.repeat, args.process_repeat,
                                               args.process_duration)
            results["load_after"] = _loadavg()
            print(report_targets(results, argv))
            if args.json:
                Path(args.json).write_text(json.dumps(results, indent=1, default=float))
                print(f"\nwrote {args.json}")
            return 0
        for loop in LOOPS:
            for dist in DISTURBANCES:
                print(f"timing {loop} loop, disturbance {dist}: symdesign, solve_ivp ...",
                      file=sys.stderr)
                sc = bench_scenario(loop, dist, args.duration, args.repeat)
                print(f"  python-control (limit {args.pc_time_limit:g} s) ...", file=sys.stderr)
                pc = run_python_control(LOOPS[loop], dist, args.duration, args.pc_time_limit, env)
                pc["simulated"] = sc["rows"][SYM_ROW]["simulated"]
                sc["rows"]["python-control"] = pc
                results["scenarios"].append(sc)
        results["load_after"] = _loadavg()
    print(report(results, args, argv))
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1, default=float))
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
