#!/usr/bin/python3
"""Writes a synthetic fmpc results folder that follows docs/outputs.md exactly.

    make_fixture.py OUT [--controllers fmpc,ltv] [--duration 10] [--dt 0.001]
                    [--track FILE] [--no-corridor] [--plot]

Default: the `paper` comparison (straight line, then a constant-curvature arc
entered at t ~ 2.2 s, time-varying reference speed), FMPC and LTV MPC, 10 s at
1 ms (10001 rows per CSV). `--track` follows a TUMFTM centre line instead
(x_m,y_m,w_tr_right_m,w_tr_left_m; race-track lap, e.g. 90 s). `open_loop` is
accepted as a controller. `--plot` then runs python/fmpc_report.py on OUT (as
`fmpc compare` does at its end).

The signals are not a simulation: each controller's tracking errors are the
response of a damped second-order system to the change of lateral
acceleration demand (FMPC well damped, LTV MPC oscillatory with a larger
error, as in the paper); everything else follows kinematically from them with
the default vehicle of DESIGN.md, and the metrics in summary.json are computed
from the rows written. Deterministic (fixed seed).
"""

import argparse
import json
import math
import os
import subprocess
import sys

import numpy as np

G = 9.81
VEHICLE = {"mass": 1412.0, "yaw_inertia": 1536.7, "lf": 1.06, "lr": 1.85, "cg_height": 0.52,
           "track_front": 1.6, "track_rear": 1.6, "wheel_radius": 0.325, "wheel_inertia": 0.9}
MU = 1.0
TS = 0.05  # MPC sample time [s]
# Per controller: natural frequency [rad/s], damping [-], lateral-error gain
# [m per m/s^2 change of lateral demand], speed-error gain [s], median solve
# time [us], steering oscillation [rad], typical QP iterations.
CONTROLLERS = {
    "fmpc": dict(label="FMPC (continuous flat feedforward)", omega=4.0, zeta=0.85, gain=0.012,
                 vgain=0.06, solve_us=18.0, steer_osc=0.002, iters=8, spike=1800.0),
    "fmpc_held": dict(label="FMPC (forces held for T_s)", omega=3.5, zeta=0.7, gain=0.02,
                      vgain=0.07, solve_us=18.0, steer_osc=0.004, iters=8, spike=1500.0),
    "ltv": dict(label="LTV MPC", omega=2.6, zeta=0.35, gain=0.05, vgain=0.03, solve_us=160.0,
                steer_osc=0.012, iters=18, spike=0.0),
    "open_loop": dict(label="open loop (constant steering)", omega=0.0, zeta=0.0, gain=0.0,
                      vgain=0.0, solve_us=0.0, steer_osc=0.0, iters=0, spike=0.0),
}

RUN_HEADER = (
    "t,x,y,psi,vx,vy,yaw_rate,ax,ay,s,e,heading_error,speed_error,v_tangential,v_ref,psi_path,"
    "psi_ref,vy_limit,yaw_rate_limit,fx_cmd,fy_cmd,mz_cmd,fx,fy,mz,delta_fl,delta_fr,delta_rl,"
    "delta_rr,torque_fl,torque_fr,torque_rl,torque_rr,slip_ratio_fl,slip_ratio_fr,slip_ratio_rl,"
    "slip_ratio_rr,slip_angle_fl,slip_angle_fr,slip_angle_rl,slip_angle_rr,fz_fl,fz_fr,fz_rl,"
    "fz_rr,solve_time_us,qp_iterations,mpc_step,status,fallback").split(",")


class Path:
    """Reference path tabulated every 0.5 m: s, x, y, psi (continuous), kappa, v_ref, widths."""

    def __init__(self, s, x, y, psi, kappa, v_ref, wl, wr, closed):
        self.s, self.x, self.y, self.psi, self.kappa = s, x, y, psi, kappa
        self.v_ref, self.wl, self.wr, self.closed = v_ref, wl, wr, closed
        self.length = s[-1] + (0.5 if closed else 0.0)

    def at(self, s, values):
        if self.closed:
            laps = np.floor(s / self.length)
            sm = s - laps * self.length
            out = np.interp(sm, np.r_[self.s, self.length], np.r_[values, values[0]])
            if values is self.psi:  # continuous heading over laps
                turn = self.psi[-1] + (self.psi[-1] - self.psi[-2]) - self.psi[0]
                out = out + laps * turn
            return out
        return np.interp(s, self.s, values)


def paper_path(corridor):
    s = np.arange(0.0, 260.0 + 1e-9, 0.5)
    s_jump, kappa0 = 35.5, 1.0 / 60.0  # curvature 0 -> 1/60 m at s = 35.5 m (t ~ 2.2 s)
    kappa = np.where(s < s_jump, 0.0, kappa0)
    psi = np.where(s < s_jump, 0.0, kappa0 * (s - s_jump))
    x = np.where(s < s_jump, s, s_jump + np.sin(psi) / kappa0)
    y = np.where(s < s_jump, 0.0, (1.0 - np.cos(psi)) / kappa0)
    v_ref = 15.0 + 2.0 * np.sin(2.0 * math.pi * s / 120.0)
    w = np.full_like(s, 3.5) if corridor else np.full_like(s, np.nan)
    return Path(s, x, y, psi, kappa, v_ref, w, w.copy(), closed=False)


def track_path(file, corridor):
    data = np.loadtxt(file, delimiter=",", comments="#")
    px, py, wr, wl = data[:, 0], data[:, 1], data[:, 2], data[:, 3]
    seg = np.hypot(np.diff(np.r_[px, px[0]]), np.diff(np.r_[py, py[0]]))
    sp = np.r_[0.0, np.cumsum(seg)]
    length = sp[-1]
    s = np.arange(0.0, length, 0.5)
    x = np.interp(s, sp, np.r_[px, px[0]])
    y = np.interp(s, sp, np.r_[py, py[0]])
    # smooth the 5 m polyline with a circular moving average before differentiating
    k = 41
    kern = np.ones(k) / k
    xs = np.convolve(np.r_[x[-k:], x, x[:k]], kern, "same")[k:-k]
    ys = np.convolve(np.r_[y[-k:], y, y[:k]], kern, "same")[k:-k]
    dx, dy = np.gradient(xs, 0.5), np.gradient(ys, 0.5)
    psi = np.unwrap(np.arctan2(dy, dx))
    kappa = np.convolve(np.r_[np.zeros(k), np.gradient(psi, 0.5), np.zeros(k)], kern, "same")[k:-k]
    v_ref = np.clip(np.sqrt(0.7 * MU * G / np.maximum(np.abs(kappa), 1e-4)), 12.0, 45.0)
    v_ref = np.convolve(np.r_[v_ref[-k:], v_ref, v_ref[:k]], np.ones(k) / k, "same")[k:-k]
    w_l = np.interp(s, sp, np.r_[wl, wl[0]]) if corridor else np.full_like(s, np.nan)
    w_r = np.interp(s, sp, np.r_[wr, wr[0]]) if corridor else np.full_like(s, np.nan)
    return Path(s, xs, ys, psi, kappa, v_ref, w_l, w_r, closed=True)


def simulate(path, name, duration, dt, rng):
    p = CONTROLLERS[name]
    n = int(round(duration / dt)) + 1
    t = np.arange(n) * dt
    s = np.empty(n)
    e = np.empty(n)
    de = np.empty(n)
    v_err = np.empty(n)
    s_k, e_k, de_k, v_k = 0.0, 0.0, 0.0, 0.0
    ds = path.s[1] - path.s[0]
    kap, vr = path.kappa, path.v_ref
    m = len(path.s)
    ay_prev, vr_prev = None, None
    w, z = p["omega"], p["zeta"]
    for k in range(n):
        q = s_k / ds
        i = int(q) % m
        j = (i + 1) % m if path.closed else min(i + 1, m - 1)
        f = q - int(q)
        kappa_k = kap[i] + f * (kap[j] - kap[i])
        vref_k = vr[i] + f * (vr[j] - vr[i])
        # lateral demand seen through a 0.1 s lag: a curvature jump is a
        # smooth (not impulsive) disturbance of the error dynamics
        ay_raw = kappa_k * vref_k * vref_k
        ay_dem = ay_raw if ay_prev is None else ay_prev + dt / 0.1 * (ay_raw - ay_prev)
        dem_rate = 0.0 if ay_prev is None else (ay_dem - ay_prev) / dt
        dv_rate = 0.0 if vr_prev is None else (vref_k - vr_prev) / dt
        ay_prev, vr_prev = ay_dem, vref_k
        s[k], e[k], de[k], v_err[k] = s_k, e_k, de_k, v_k
        if name == "open_loop":
            v_k = 0.0
            e_k = e_k + dt * de_k
            de_k = de_k + dt * (-0.02 * ay_dem)  # drifts outwards: no feedback
        else:
            dde = -w * w * e_k - 2.0 * z * w * de_k - p["gain"] * w * dem_rate
            e_k, de_k = e_k + dt * de_k, de_k + dt * dde
            v_k = v_k + dt * (-v_k / 0.4 - p["vgain"] * dv_rate - p["vgain"] * 0.02 * abs(dem_rate))
        s_k = s_k + dt * (vref_k + v_k)
    return t, s, e, de, v_err


def first_order_lag(u, dt, tau):
    y = np.empty_like(u)
    a = dt / (tau + dt)
    acc = u[0]
    for k in range(len(u)):
        acc += a * (u[k] - acc)
        y[k] = acc
    return y


def build_run(path, name, duration, dt, rng):
    p = CONTROLLERS[name]
    veh = VEHICLE
    mass, iz, lf, lr = veh["mass"], veh["yaw_inertia"], veh["lf"], veh["lr"]
    wheelbase, half_track, radius = lf + lr, veh["track_front"] / 2.0, veh["wheel_radius"]
    t, s, e, de, v_err = simulate(path, name, duration, dt, rng)
    n = len(t)
    kappa = path.at(s, path.kappa)
    v_ref = path.at(s, path.v_ref)
    psi_path = path.at(s, path.psi)
    V = v_ref + v_err
    # steady-state sideslip of the linear single-track car; psi_pv = -beta
    beta_ss = kappa * (lr - 0.0025 * V * V)
    in_curve = first_order_lag((np.abs(kappa) > 0).astype(float), dt, 0.3)
    osc = p["steer_osc"] * np.sin(2.0 * math.pi * 1.7 * t) * in_curve
    # the car's sideslip builds up with a lag (the reference psi_pv = -beta_ss jumps with kappa)
    beta = first_order_lag(first_order_lag(beta_ss, dt, 0.08), dt, 0.08) + 0.5 * osc
    psi_ref = psi_path - beta_ss
    # the body turns in with a lag, so the yaw rate has no jump where kappa jumps
    psi_turn = first_order_lag(first_order_lag(psi_path, dt, 0.04), dt, 0.04)
    psi = psi_turn - beta + np.arcsin(np.clip(de / np.maximum(V, 1.0), -1.0, 1.0))
    heading_error = psi - psi_ref
    x = path.at(s, path.x) - e * np.sin(psi_path)
    y = path.at(s, path.y) + e * np.cos(psi_path)
    vx, vy = V * np.cos(beta), V * np.sin(beta)
    yaw_rate = np.gradient(psi, dt)
    dV = np.gradient(V, dt)
    ax_body = dV - vy * yaw_rate
    ay_body = V * V * kappa + np.gradient(de, dt)
    vy_limit = 0.02 * vx * MU * G
    yaw_rate_limit = 0.85 * MU * G / np.maximum(vx, 1.0)
    drag = 0.5 * 1.2 * 0.7 * 2.2 * V * V + 0.012 * mass * G
    fx = mass * ax_body + drag
    fy = mass * ay_body
    mz = iz * np.gradient(yaw_rate, dt)
    noise = rng.normal(0.0, 1.0, (3, n))
    fx_cmd = fx + 25.0 * noise[0]
    fy_cmd = fy + 40.0 * noise[1]
    mz_cmd = mz + 15.0 * noise[2]
    if p["spike"]:  # the FMPC torque spike at the curvature jump (paper Fig. 8)
        t_jump = t[np.argmax(np.abs(np.diff(kappa, prepend=kappa[0])))]
        fx_cmd = fx_cmd + p["spike"] * np.exp(-0.5 * ((t - t_jump) / 0.03) ** 2)
    # achieved forces lag the commands (actuators)
    fx_ach, fy_ach, mz_ach = (first_order_lag(u, dt, 0.02) for u in (fx_cmd, fy_cmd, mz_cmd))
    if name == "open_loop":
        fx_cmd, fy_cmd, mz_cmd = np.zeros(n), np.zeros(n), np.zeros(n)
    steer = np.arctan(wheelbase * kappa) + 0.002 * ay_body + osc
    ack = half_track * kappa * steer
    delta = {"fl": steer * 0.75 + ack, "fr": steer * 0.75 - ack,
             "rl": -0.25 * steer - 0.5 * osc, "rr": -0.25 * steer - 0.5 * osc}
    if name == "open_loop":
        delta = {k: np.full(n, 0.01) for k in delta}
    for k in delta:
        delta[k] = first_order_lag(delta[k], dt, 0.05)
    split = mz_ach / (2.0 * half_track) * radius / 2.0
    torque = {"fl": radius * fx_ach / 4.0 - split, "fr": radius * fx_ach / 4.0 + split,
              "rl": radius * fx_ach / 4.0 - split, "rr": radius * fx_ach / 4.0 + split}
    fz_static = {"fl": mass * G * lr / wheelbase / 2.0, "fr": mass * G * lr / wheelbase / 2.0,
                 "rl": mass * G * lf / wheelbase / 2.0, "rr": mass * G * lf / wheelbase / 2.0}
    lat = mass * ay_body * veh["cg_height"] / (2.0 * veh["track_front"]) / 2.0
    lon = mass * ax_body * veh["cg_height"] / wheelbase / 2.0
    fz = {"fl": fz_static["fl"] - lat - lon, "fr": fz_static["fr"] + lat - lon,
          "rl": fz_static["rl"] - lat + lon, "rr": fz_static["rr"] + lat + lon}
    slip_ratio = {k: torque[k] / radius / 1.0e5 for k in torque}
    slip_angle = {k: delta[k] - (vy + (lf if k[0] == "f" else -lr) * yaw_rate) / np.maximum(vx, 1.0)
                  for k in delta}

    mpc_step = np.zeros(n)
    mpc_step[::int(round(TS / dt))] = 1.0
    steps = np.flatnonzero(mpc_step)
    solve = np.zeros(n)
    iters = np.zeros(n)
    status = np.array(["open_loop" if name == "open_loop" else "solved"] * n, dtype=object)
    fallback = np.zeros(n)
    if name != "open_loop":
        st = p["solve_us"] * np.exp(rng.normal(0.0, 0.25, steps.size))
        st[rng.random(steps.size) < 0.02] *= 3.0  # occasional slow solves (cache, preemption)
        it = np.maximum(1, np.round(p["iters"] * np.exp(rng.normal(0.0, 0.2, steps.size))))
        index = np.searchsorted(steps, np.arange(n), side="right") - 1  # latest MPC step
        solve, iters = st[index], it[index]
        if name == "ltv" and steps.size > 61:  # one iteration cap with a fallback
            k0, k1 = steps[60], steps[61]
            status[k0:k1] = "max_iterations"
            fallback[k0:k1] = 1.0
            iters[k0:k1] = 50
    cols = {
        "t": t, "x": x, "y": y, "psi": psi, "vx": vx, "vy": vy, "yaw_rate": yaw_rate,
        "ax": ax_body, "ay": ay_body, "s": s, "e": e, "heading_error": heading_error,
        "speed_error": v_err, "v_tangential": V, "v_ref": v_ref, "psi_path": psi_path,
        "psi_ref": psi_ref, "vy_limit": vy_limit, "yaw_rate_limit": yaw_rate_limit,
        "fx_cmd": fx_cmd, "fy_cmd": fy_cmd, "mz_cmd": mz_cmd, "fx": fx_ach, "fy": fy_ach, "mz": mz_ach,
        "solve_time_us": solve, "qp_iterations": iters, "mpc_step": mpc_step, "status": status,
        "fallback": fallback,
    }
    for w in ("fl", "fr", "rl", "rr"):
        cols[f"delta_{w}"], cols[f"torque_{w}"] = delta[w], torque[w]
        cols[f"slip_ratio_{w}"], cols[f"slip_angle_{w}"], cols[f"fz_{w}"] = slip_ratio[w], slip_angle[w], fz[w]
    return cols


def metrics(cols, name, dt, wall):
    def rms(v):
        return float(np.sqrt(np.mean(v * v)))
    steps = cols["mpc_step"] == 1.0
    closed = name != "open_loop"
    st = cols["solve_time_us"][steps] if closed else np.zeros(1)
    it = cols["qp_iterations"][steps] if closed else np.zeros(1)
    steer_rate = np.diff(np.stack([cols[f"delta_{w}"] for w in ("fl", "fr", "rl", "rr")]), axis=1) / dt
    torque_rate = np.diff(np.stack([cols[f"torque_{w}"] for w in ("fl", "fr", "rl", "rr")]), axis=1) / dt
    failures = int(np.sum([s not in ("solved", "open_loop") for s, k in zip(cols["status"], steps) if k]))
    return {
        "rms_lateral_error_m": rms(cols["e"]), "max_lateral_error_m": float(np.max(np.abs(cols["e"]))),
        "rms_heading_error_rad": rms(cols["heading_error"]),
        "max_heading_error_rad": float(np.max(np.abs(cols["heading_error"]))),
        "rms_speed_error_mps": rms(cols["speed_error"]),
        "max_speed_error_mps": float(np.max(np.abs(cols["speed_error"]))),
        "peak_vy_ratio": float(np.max(np.abs(cols["vy"]) / cols["vy_limit"])),
        "peak_yaw_rate_ratio": float(np.max(np.abs(cols["yaw_rate"]) / cols["yaw_rate_limit"])),
        "rms_steer_rate_radps": rms(steer_rate), "rms_torque_rate_nmps": rms(torque_rate),
        "solve_time_us": {"mean": float(np.mean(st)), "p50": float(np.percentile(st, 50)),
                          "p99": float(np.percentile(st, 99)), "max": float(np.max(st))},
        "qp_iterations": {"mean": float(np.mean(it)), "max": int(np.max(it))},
        "qp_failures": failures, "fallbacks": int(np.sum(cols["fallback"][steps])),
        "completed": True, "termination": "finished",
        "distance_m": float(cols["s"][-1] - cols["s"][0]), "sim_time_s": float(cols["t"][-1]),
        "wall_time_s": wall,
    }


def write_atomic(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def fmt(v):
    return repr(float(v)) if np.isfinite(v) else ("nan" if np.isnan(v) else ("inf" if v > 0 else "-inf"))


def write_run_csv(path, cols):
    names = RUN_HEADER
    n = len(cols["t"])
    text_cols = []
    for name in names:
        v = cols[name]
        if name == "status":
            text_cols.append(list(v))
        elif name in ("qp_iterations", "mpc_step", "fallback"):
            text_cols.append([str(int(a)) for a in v])
        else:
            text_cols.append(np.char.mod("%.9g", v).tolist())
    lines = [",".join(names)]
    lines.extend(",".join(row) for row in zip(*text_cols))
    assert len(lines) == n + 1
    write_atomic(path, "\n".join(lines) + "\n")


def write_reference_csv(path, ref):
    lines = ["s,x,y,psi,kappa,v_ref,width_left,width_right"]
    for k in range(len(ref.s)):
        wl = "" if np.isnan(ref.wl[k]) else f"{ref.wl[k]:.3f}"
        wr = "" if np.isnan(ref.wr[k]) else f"{ref.wr[k]:.3f}"
        lines.append(f"{ref.s[k]:.3f},{ref.x[k]:.6f},{ref.y[k]:.6f},{ref.psi[k]:.9f},"
                     f"{ref.kappa[k]:.9g},{ref.v_ref[k]:.6f},{wl},{wr}")
    write_atomic(path, "\n".join(lines) + "\n")


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--controllers", default="fmpc,ltv")
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--dt", type=float, default=0.001)
    parser.add_argument("--track", help="TUMFTM centre-line CSV instead of the paper path")
    parser.add_argument("--no-corridor", action="store_true")
    parser.add_argument("--plot", action="store_true", help="then run python/fmpc_report.py on OUT")
    args = parser.parse_args(argv)
    names = [c.strip() for c in args.controllers.split(",") if c.strip()]
    for c in names:
        if c not in CONTROLLERS:
            parser.error(f"unknown controller {c}")
    rng = np.random.default_rng(20240611)
    path = track_path(args.track, not args.no_corridor) if args.track else paper_path(not args.no_corridor)
    os.makedirs(args.out, exist_ok=True)
    runs = []
    for c in names:
        cols = build_run(path, c, args.duration, args.dt, rng)
        write_run_csv(os.path.join(args.out, c + ".csv"), cols)
        runs.append({"controller": c, "label": CONTROLLERS[c]["label"], "csv": c + ".csv",
                     "metrics": metrics(cols, c, args.dt, 0.4 if c == "ltv" else 0.12)})
    write_reference_csv(os.path.join(args.out, "reference.csv"), path)
    scenario = os.path.splitext(os.path.basename(args.track))[0].lower() if args.track else "paper"
    settings = {
        "name": scenario, "duration": args.duration, "dt": args.dt, "seed": 1,
        "path": ({"file": args.track} if args.track else
                 {"type": "line_arc", "straight_length": 35.5, "curvature": 1.0 / 60.0}),
        "speed": {"profile": "curvature_limited" if args.track else "sine", "mean": 15.0, "amplitude": 2.0},
        "road": {"mu": MU},
        "vehicle": dict(VEHICLE, file="vehicles/c_class_hatchback.yaml", tyre="pacejka"),
        "mpc": {"prediction_horizon": 10, "control_horizon": 1, "sample_time": TS},
        "fmpc": {"r": [1.46, 9.13, 4.07], "q_e": 34.08, "q_psi": 96.15, "q_v": 40.73,
                 "feedforward": "continuous"},
        "ltv": {"r_fx": 3.41e-4, "r_fy": 2.13e-4, "r_mz": 4.5e-3, "q_e": 10225.0, "q_psi": 28846.0,
                "q_v": 12220.0},
    }
    summary = {"scenario": scenario,
               "description": ("SYNTHETIC FIXTURE (tests/report/make_fixture.py), not a simulation: "
                               + ("race-track lap" if args.track else
                                  "straight line then a curve with time-varying reference speed")),
               "settings": settings, "runs": runs}
    write_atomic(os.path.join(args.out, "summary.json"), json.dumps(summary, indent=2) + "\n")
    if args.plot:
        script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python",
                              "fmpc_report.py")
        return subprocess.call([sys.executable, script, args.out])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
