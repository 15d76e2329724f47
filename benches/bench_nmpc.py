"""NMPC closed loop: nonholo's ``Nmpc`` vs CasADi + IPOPT (warm-started) and CasADi + fatrop on
the same optimal-control problem, same run.

The problem (``docs/nmpc.md``, the course of ``nonholo_mpc::nmpc::course``): unicycle, RK4,
``N = 20``, ``dt = 0.05 s``, ``|v| ≤ 1``, ``|ω| ≤ 2``; cost ``Σ ‖x_{k+1} − x_r‖²_Q + ‖u_k − u_r‖²_R``
with ``Q = P = diag(10, 10, 0.1)``, ``R = diag(0.1, 0.1)`` (the reference heading unwrapped to the
initial guess); a diamond of half-diagonal 3 m (one lap in 40 s from (3, 0)); six discs of
radius 0.3–0.5 m whose centres sit 0.40–0.50 m off the path; the robot disc (0.2 m) keeps a
0.1 m margin, soft with an exact L1 penalty (weight 1000); 800 closed-loop steps on an RK4 plant.

- nonholo: ``Nmpc(Unicycle())`` from Python, one ``control`` call per step (the call's wall time,
  binding included), as SQP to convergence (its default, at most 5 iterations) and as a
  real-time iteration (``max_sqp_iter=1``). Its QPs constrain the 4 nearest discs per stage,
  linearised at every SQP iterate.
- CasADi (multiple shooting, ``nlpsol`` on SX; every disc at every stage with its exact
  distance; the terminal stage's disc rows hard, the layout fatrop needs, which changes nothing
  here since no slack is ever used): IPOPT warm-started from the shifted previous primal and
  dual solution (``warm_start_init_point``), and fatrop (its structure detected from the
  stage-wise ordering: per stage the gap-closing rows ``x_{k+1} − F(x_k, u_k)`` first, then the
  stage's path constraints, as CasADi's fatrop interface reads the Jacobian; warm-started the
  same way).

Prints, per configuration: median and p99 step time, collisions (steps with a negative disc
clearance), the minimum clearance, the position RMS, and the ratios against nonholo's default.
Never asserts on time. ``pip install casadi`` (bench only); without it the script says so.

    python benches/bench_nmpc.py [--steps 800] [--quick]
"""

from __future__ import annotations

import argparse
import time
from typing import Any, Callable

import numpy as np

import nonholo

N, DT, V_MAX, W_MAX = 20, 0.05, 1.0, 2.0
Q = np.array([10.0, 10.0, 0.1])
R = np.array([0.1, 0.1])
RADIUS, MARGIN, RHO = 0.2, 0.1, 1000.0
SPOTS = [
    (0, 0.3, 0.45, 0.4),
    (0, 0.75, -0.4, 0.3),
    (1, 0.5, 0.5, 0.5),
    (2, 0.4, -0.45, 0.45),
    (3, 0.3, 0.4, 0.35),
    (3, 0.75, -0.5, 0.5),
]
START = np.array([3.0, 0.0, 3 * np.pi / 4])


def discs() -> list[tuple[np.ndarray, float]]:
    v = np.array([[3.0, 0.0], [0.0, 3.0], [-3.0, 0.0], [0.0, -3.0]])
    out = []
    for e, f, off, r in SPOTS:
        a, b = v[e], v[(e + 1) % 4]
        mid = (a + b) / 2
        out.append((a + f * (b - a) + off * mid / np.linalg.norm(mid), r))
    return out


DISCS = discs()
DIAMOND = nonholo.Diamond(3.0, 2 * np.pi / 40, timing="constant_speed")


def references(t: float) -> tuple[np.ndarray, np.ndarray]:
    """``x_r`` at ``t_1 … t_N`` ``(N, 3)`` and ``u_r`` at ``t_0 … t_{N−1}`` ``(N, 2)``."""
    ts = t + DT * np.arange(N + 1)
    pos, vel, acc = DIAMOND.sample(ts)
    heading = np.arctan2(vel[:, 1], vel[:, 0])
    speed = np.linalg.norm(vel, axis=1)
    v2 = np.maximum(speed**2, 1e-24)
    turn = np.where(speed**2 > 1e-24, (vel[:, 0] * acc[:, 1] - vel[:, 1] * acc[:, 0]) / v2, 0.0)
    x_r = np.column_stack([pos[1:], heading[1:]])
    return x_r, np.column_stack([speed[:-1], turn[:-1]])


def rk4(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    f = lambda s: np.array([u[0] * np.cos(s[2]), u[0] * np.sin(s[2]), u[1]])  # noqa: E731
    k1 = f(x)
    k2 = f(x + 0.5 * DT * k1)
    k3 = f(x + 0.5 * DT * k2)
    k4 = f(x + DT * k3)
    return x + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def clearance(p: np.ndarray) -> float:
    return min(float(np.linalg.norm(p - c)) - r - RADIUS for c, r in DISCS)


def closed_loop(step: Callable[[float, np.ndarray], np.ndarray], steps: int) -> dict[str, Any]:
    x = START.copy()
    times, sq, collisions, clear = [], 0.0, 0, np.inf
    for k in range(steps):
        t = k * DT
        t0 = time.perf_counter()
        u = step(t, x)
        times.append(time.perf_counter() - t0)
        x = rk4(x, np.clip(u, [-V_MAX, -W_MAX], [V_MAX, W_MAX]))
        x[2] = (x[2] + np.pi) % (2 * np.pi) - np.pi
        pos = DIAMOND.sample(t + DT)[0]
        sq += float(np.sum((x[:2] - pos) ** 2))
        c = clearance(x[:2])
        collisions += c < 0
        clear = min(clear, c)
    us = np.array(times) * 1e6
    return {
        "median": float(np.median(us)),
        "p99": float(np.percentile(us, 99)),
        "collisions": int(collisions),
        "clearance": clear,
        "rms": float(np.sqrt(sq / steps)),
    }


def nonholo_step(**settings: Any) -> Callable[[float, np.ndarray], np.ndarray]:
    law = nonholo.Nmpc(nonholo.Unicycle(), **settings)
    field = nonholo.ObstacleField([nonholo.Obstacle.circle(r, c) for c, r in DISCS])

    def step(t: float, x: np.ndarray) -> np.ndarray:
        u, _ = law.control(x, t, DIAMOND, obstacles=field)
        return u

    return step


def casadi_step(solver_name: str) -> Callable[[float, np.ndarray], np.ndarray]:
    import casadi as ca

    m = len(DISCS)
    x_s, u_s = ca.SX.sym("x", 3), ca.SX.sym("u", 2)

    def f(s: Any, u: Any) -> Any:
        return ca.vertcat(u[0] * ca.cos(s[2]), u[0] * ca.sin(s[2]), u[1])

    k1 = f(x_s, u_s)
    k2 = f(x_s + 0.5 * DT * k1, u_s)
    k3 = f(x_s + 0.5 * DT * k2, u_s)
    k4 = f(x_s + DT * k3, u_s)
    step_fn = ca.Function("F", [x_s, u_s], [x_s + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    # Stage-wise variables and constraints, the layout fatrop's structure detection reads:
    # stage k holds x_k and (u_k, s_k); its rows are the dynamics x_{k+1} = F(x_k, u_k) first
    # (the Jacobian must start with a gap-closing row), then its path constraints on x_k, u_k,
    # s_k only (x_0 = x_meas at stage 0, the soft disc rows of x_k with their slacks at stages
    # 1 … N−1); the terminal stage holds x_N and its disc rows, hard (it has no slack variables;
    # in this run every slack is 0, so the soft and hard forms agree).
    xs = [ca.SX.sym(f"x{k}", 3) for k in range(N + 1)]
    us = [ca.SX.sym(f"u{k}", 2) for k in range(N)]
    ss = [ca.SX.sym(f"s{k}", m) for k in range(N)]
    par = ca.SX.sym("par", 3 + 5 * N)  # x_meas, then (x_r, u_r) per stage
    w, lbw, ubw, g, lbg, ubg, cost = [], [], [], [], [], [], 0

    def disc_rows(x: Any, slack: Any) -> None:
        for j, (c, r) in enumerate(DISCS):
            d = ca.sqrt((x[0] - c[0]) ** 2 + (x[1] - c[1]) ** 2) - r - RADIUS
            g.append(d - MARGIN + (slack[j] if slack is not None else 0))
            lbg.append(0.0)
            ubg.append(np.inf)

    for k in range(N):
        w += [xs[k], us[k], ss[k]]
        lbw += [-np.inf] * 3 + [-V_MAX, -W_MAX] + [0.0] * m
        # Stage 0's slacks are unused (x_0 is measured): fixed at 0.
        ubw += [np.inf] * 3 + [V_MAX, W_MAX] + ([0.0] * m if k == 0 else [np.inf] * m)
        # fatrop's order: the gap-closing rows of stage k first, then its path constraints.
        g.append(xs[k + 1] - step_fn(xs[k], us[k]))
        lbg += [0.0] * 3
        ubg += [0.0] * 3
        if k == 0:
            g.append(xs[0] - par[:3])
            lbg += [0.0] * 3
            ubg += [0.0] * 3
        else:
            disc_rows(xs[k], ss[k])
            cost += RHO * ca.sum1(ss[k])
        xr, ur = par[3 + 5 * k : 6 + 5 * k], par[6 + 5 * k : 8 + 5 * k]
        du = us[k] - ur
        e = xs[k + 1] - xr
        cost += ca.dot(R * du, du) + ca.dot(Q * e, e)
    w.append(xs[N])
    lbw += [-np.inf] * 3
    ubw += [np.inf] * 3
    disc_rows(xs[N], None)
    nlp = {"x": ca.vertcat(*w), "f": cost, "g": ca.vertcat(*g), "p": par}
    if solver_name == "ipopt":
        opts = {
            "ipopt.print_level": 0,
            "print_time": 0,
            "ipopt.sb": "yes",
            "ipopt.warm_start_init_point": "yes",
            "ipopt.mu_init": 1e-3,
        }
    else:
        equality = [bool(lo == hi) for lo, hi in zip(lbg, ubg)]
        opts = {"structure_detection": "auto", "equality": equality, "print_time": 0, "fatrop.print_level": 0}
    solver = ca.nlpsol("nmpc", solver_name, nlp, opts)
    lbw_a, ubw_a, lbg_a, ubg_a = map(np.array, (lbw, ubw, lbg, ubg))
    stage = 3 + 2 + m
    state: dict[str, Any] = {}

    def step(t: float, x: np.ndarray) -> np.ndarray:
        x_r, u_r = references(t)
        if "w" in state:  # shift by one stage, the last repeated
            wprev = state["w"]
            w0 = np.concatenate([wprev[stage:-3], wprev[-3 - stage : -3], wprev[-3:]])
            lam_g = state["lam_g"]
            lam_x = state["lam_x"]
        else:
            w0 = np.zeros(N * stage + 3)
            xg = x.copy()
            for k in range(N):
                w0[k * stage : k * stage + 3] = xg
                w0[k * stage + 3 : k * stage + 5] = u_r[k]
                xg = rk4(xg, u_r[k])
            w0[-3:] = xg
            lam_g, lam_x = None, None
        w0[:3] = x
        # The reference heading unwrapped to the guess's headings.
        guess_heading = np.append(w0[stage + 2 :: stage], w0[-1])[:N]
        x_r[:, 2] = guess_heading + (x_r[:, 2] - guess_heading + np.pi) % (2 * np.pi) - np.pi
        p = np.concatenate([x, np.column_stack([x_r, u_r]).ravel()])
        kw: dict[str, Any] = {"x0": w0, "p": p, "lbx": lbw_a, "ubx": ubw_a, "lbg": lbg_a, "ubg": ubg_a}
        if lam_g is not None:
            kw["lam_g0"], kw["lam_x0"] = lam_g, lam_x
        sol = solver(**kw)
        state["w"] = np.array(sol["x"]).ravel()
        state["lam_g"] = np.array(sol["lam_g"]).ravel()
        state["lam_x"] = np.array(sol["lam_x"]).ravel()
        return state["w"][3:5].copy()

    return step


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=800)
    ap.add_argument("--quick", action="store_true", help="200 steps")
    args = ap.parse_args()
    steps = 200 if args.quick else args.steps
    rows: dict[str, dict[str, Any]] = {}
    rows["nonholo SQP (default)"] = closed_loop(nonholo_step(), steps)
    rows["nonholo RTI"] = closed_loop(nonholo_step(max_sqp_iter=1), steps)
    try:
        import casadi  # noqa: F401
    except ImportError:
        print("casadi not installed (pip install casadi): skipping IPOPT and fatrop")
    else:
        for name in ("ipopt", "fatrop"):
            try:
                rows[f"casadi {name}"] = closed_loop(casadi_step(name), steps)
            except Exception as exc:  # a peer that fails is reported, not fatal
                lines = [ln for ln in str(exc).splitlines() if ln.strip()]
                print(f"casadi {name}: not run ({type(exc).__name__}: {' / '.join(lines[-3:-1])[:300]})")
    base = rows["nonholo SQP (default)"]["median"]
    print(f"NMPC closed loop, {steps} steps (N = {N}, dt = {DT}, six discs, margin {MARGIN} m)")
    print(
        f"{'':24} {'median us':>10} {'p99 us':>10} {'collisions':>10} {'min clear m':>12} {'RMS m':>8}"
        f" {'median / nonholo':>17}"
    )
    for name, r in rows.items():
        print(
            f"{name:24} {r['median']:10.1f} {r['p99']:10.1f} {r['collisions']:10d} {r['clearance']:12.4f} "
            f"{r['rms']:8.4f} {r['median'] / base:16.1f}x"
        )


if __name__ == "__main__":
    main()
