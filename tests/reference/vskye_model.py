#!/usr/bin/env python3
"""Independent reference implementation of the V-Skye flight model.

This file is an independent transcription of
vskye-model.md (the project's consolidated model document), sections 1-3 (frames, equations of
motion, rotors, aerodynamics, parameters, errata), written from that document
only. It exists to cross-check the Rust model: it flies an "open-loop"
mission (initial state + [[actuators]] table, no controller) and prints the
trajectory as CSV.

Pure Python 3.11 standard library.

Usage:
    python3 tests/reference/vskye_model.py MISSION.toml [--dt 0.001] > out.csv

Output (stdout): header t,x,y,z,u,v,w,q0,q1,q2,q3,p,q,r, then one row every
0.02 s (including t = 0 and the final time), floats printed with repr().

Choices where the document leaves things open are marked "CHOICE:" below;
in short:
  * R(q) in an RK4 stage is built from q/|q| (--raw-stage-q: from the raw
    stage q with the homogeneous formula; differs by ~1e-10..1e-9 over 4 s);
  * the F_a = 0 cut-off (V < 0.1 m/s) is evaluated in every RK4 stage; it is
    a discontinuity, so near it results are only first order in dt;
  * β is defined by the document but enters no force or moment;
  * before the first [[actuators]] entry (if its t > 0) the actuators are 0;
  * without quaternion/euler_deg the attitude is nose down (q_nd).
"""

import argparse
import csv
import math
import sys
import tomllib

# ---------------------------------------------------------------------------
# §3 Parameters (V-Skye defaults)
# ---------------------------------------------------------------------------
M = 0.74843            # kg                       (§3 table, Configuration.m)
G = 9.81               # m/s^2                    (§3)
IXX = 0.033418         # kg m^2, about X_B        (§3)
IYY = 0.016478         # kg m^2, about Y_B        (§3)
IZZ = 0.049882         # kg m^2, about Z_B        (§3)
IXZ = 4.71e-6          # kg m^2                   (§3)
X_M = 0.275            # m, rotors behind the CG  (§3)
Y_M = 0.35             # m                        (§3)
K_T = 9.8              # N per unit throttle      (§3)
K_TAU = 0.1585         # N m per unit throttle    (§3)
RHO = 1.225            # kg/m^3                   (§3 aero table)
S = 0.30               # m^2                      (§3 aero table)
CL_ALPHA = 4.0         # /rad                     (§3 aero table)
ALPHA_S = math.radians(10.0)   # stall angle      (§3 "C_Lmax = 0.444 at 10°", §2 C_L law)
CD0 = 0.03             #                          (§3)
K_IND = 0.083          #                          (§3)
CD90 = 1.2             #                          (§3)
X_AC = 0.008           # m, AC behind the CG      (§3)
V_AERO_MIN = 0.1       # m/s, F_a = 0 below       (§2 "Below V ≈ 0.1 m/s take F_a = 0")

# Build imperfections (docs/model.md; a mission's [airframe] may set these
# three and nothing else): per-rotor thrust factor, also scaling that
# rotor's reaction torque; servo zero error added to the actuated tilt;
# lateral CG offset, the CG to the right of the midplane (the body frame
# stays at the CG, so the rotor hubs and the AC move by -CG_Y in y).
THRUST_SCALE = (1.0, 1.0)      # (right, left)
TILT_OFFSET = (0.0, 0.0)       # rad, (right, left)
CG_Y = 0.0                     # m

# §2: C_L = C_Lmax sin(9 α) for |α| <= 10°, slope at zero C_Lα = 9 C_Lmax.
# Written generally as sin((π/2) α/α_s), which is sin(9α) for α_s = 10°.
CL_FREQ = (math.pi / 2.0) / ALPHA_S           # = 9 for α_s = 10°
CL_MAX = CL_ALPHA / CL_FREQ                   # = 0.4444...

# §2: J = [[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]]; its inverse in closed
# form (block x-z 2x2 plus y).
_DET_XZ = IXX * IZZ - IXZ * IXZ
JINV_XX = IZZ / _DET_XZ
JINV_ZZ = IXX / _DET_XZ
JINV_XZ = IXZ / _DET_XZ      # J^-1[0][2] = J^-1[2][0] = +Ixz/det
JINV_YY = 1.0 / IYY


# ---------------------------------------------------------------------------
# Small vector / quaternion helpers
# ---------------------------------------------------------------------------
def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0])


def quat_mul(a, b):
    """Hamilton product a ⊗ b, scalar first."""
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    return (a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0)


def quat_normalise(q):
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def rot_matrix(q):
    """§1: R(q), body -> Earth (NED), for a unit quaternion, scalar first.

    CHOICE: inside RK4 stages the quaternion is slightly off unit length; the
    document only says to renormalise after each step. Here R is built from
    q/|q| (the rotation the stage quaternion represents); see --raw-stage-q
    for the alternative (homogeneous formula on the raw q, no normalisation).
    """
    q0, q1, q2, q3 = q
    return ((q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3,
             2.0 * (q1 * q2 - q0 * q3),
             2.0 * (q1 * q3 + q0 * q2)),
            (2.0 * (q1 * q2 + q0 * q3),
             q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3,
             2.0 * (q2 * q3 - q0 * q1)),
            (2.0 * (q1 * q3 - q0 * q2),
             2.0 * (q2 * q3 + q0 * q1),
             q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3))


def mat_vec(R, v):
    return (R[0][0] * v[0] + R[0][1] * v[1] + R[0][2] * v[2],
            R[1][0] * v[0] + R[1][1] * v[1] + R[1][2] * v[2],
            R[2][0] * v[0] + R[2][1] * v[1] + R[2][2] * v[2])


def mat_t_vec(R, v):
    """R^T v: [BE] = R(q)^T maps Earth vectors into body axes (§1, eq. 49)."""
    return (R[0][0] * v[0] + R[1][0] * v[1] + R[2][0] * v[2],
            R[0][1] * v[0] + R[1][1] * v[1] + R[2][1] * v[2],
            R[0][2] * v[0] + R[1][2] * v[1] + R[2][2] * v[2])


def euler321_to_quat(roll, pitch, yaw):
    """3-2-1 (yaw, pitch, roll) Euler angles -> q = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ)."""
    cr, sr = math.cos(roll / 2.0), math.sin(roll / 2.0)
    cp, sp = math.cos(pitch / 2.0), math.sin(pitch / 2.0)
    cy, sy = math.cos(yaw / 2.0), math.sin(yaw / 2.0)
    return (cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)


# ---------------------------------------------------------------------------
# §2 Aerodynamic coefficients over α ∈ (-π, π]
# ---------------------------------------------------------------------------
def wrap_pi(a):
    """Wrap an angle into (-π, π]."""
    a = math.fmod(a + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


def cl_front(alpha):
    """C_L for |α| <= 90° (§2, the first two bullets of the C_L law)."""
    a = abs(alpha)
    if a <= ALPHA_S:
        return CL_MAX * math.sin(CL_FREQ * alpha)          # C_Lmax sin(9α)
    t = (a - ALPHA_S) / (math.pi / 2.0 - ALPHA_S)
    return math.copysign(1.0, alpha) * CL_MAX * (1.0 - 3.0 * t * t + 2.0 * t * t * t)


def lift_coefficient(alpha):
    """§2: C_L(α), flat-plate symmetry C_L(α) = -C_L(wrap(π - α)) for |α| > 90°."""
    if abs(alpha) <= math.pi / 2.0:
        return cl_front(alpha)
    return -cl_front(wrap_pi(math.pi - alpha))


def drag_coefficient(alpha, cl):
    """§2: C_D = C_D0 + K C_L^2 + C_D90 sin^2 α (paper eq. 83 + flat-plate term)."""
    s = math.sin(alpha)
    return CD0 + K_IND * cl * cl + CD90 * s * s


# ---------------------------------------------------------------------------
# §2 Forces and moments in body axes, and the state derivative
# ---------------------------------------------------------------------------
def arms():
    """§2 rotor positions (eqs. 37, 39) and the aerodynamic centre behind
    the CG (eqs. 45-46), each shifted by the lateral CG offset."""
    return ((-X_M, +Y_M - CG_Y, 0.0), (-X_M, -Y_M - CG_Y, 0.0), (-X_AC, -CG_Y, 0.0))


def rotor_axis(lam):
    """§1: rotor axis in body axes a_i = (cos λ_i, 0, -sin λ_i)."""
    return (math.cos(lam), 0.0, -math.sin(lam))


def forces_moments(q_unit_R, v_b, act, wind_ned):
    """Return (F_body, M_body) = (F_g + F_T + F_a, M_T + M_a)."""
    d_r, d_l, lam_r, lam_l = act
    R = q_unit_R

    # Gravity, eq. 10: F_g = [BE] (0, 0, m g)
    fg = mat_t_vec(R, (0.0, 0.0, M * G))

    # Rotor thrust, eqs. 11-12, 18-19 (erratum eq. 11 applied: each rotor uses
    # its own tilt): T_i = k_T δ_i a_i
    # The true tilt is the actuated one plus the servo zero error.
    a_r = rotor_axis(lam_r + TILT_OFFSET[0])
    a_l = rotor_axis(lam_l + TILT_OFFSET[1])
    # Per-rotor build factor s_i on k_T (and on k_τ below).
    kt_r, kt_l = K_T * THRUST_SCALE[0], K_T * THRUST_SCALE[1]
    t_r = (kt_r * d_r * a_r[0], kt_r * d_r * a_r[1], kt_r * d_r * a_r[2])
    t_l = (kt_l * d_l * a_l[0], kt_l * d_l * a_l[1], kt_l * d_l * a_l[2])

    # Reaction torques, eqs. 41-42 (counter-rotating):
    # τ_R = +s_R k_τ δ_R a_R, τ_L = -s_L k_τ δ_L a_L
    kq_r, kq_l = K_TAU * THRUST_SCALE[0], K_TAU * THRUST_SCALE[1]
    tau_r = (kq_r * d_r * a_r[0], kq_r * d_r * a_r[1], kq_r * d_r * a_r[2])
    tau_l = (-kq_l * d_l * a_l[0], -kq_l * d_l * a_l[1], -kq_l * d_l * a_l[2])
    r_r, r_l, r_ac = arms()

    # Thrust moment, eqs. 34-44 (erratum eq. 55 applied by using vector form):
    # M_T = Σ r_i × T_i + τ_R + τ_L
    m_r = cross(r_r, t_r)
    m_l = cross(r_l, t_l)
    mt = (m_r[0] + m_l[0] + tau_r[0] + tau_l[0],
          m_r[1] + m_l[1] + tau_r[1] + tau_l[1],
          m_r[2] + m_l[2] + tau_r[2] + tau_l[2])

    # Aerodynamics, §2 (eqs. 24-26, 82-83 generalised):
    # v_a = v_B - [BE] w_E, V = |v_a|, α = atan2(w_a, u_a)
    w_b = mat_t_vec(R, wind_ned)
    ua, va, wa = v_b[0] - w_b[0], v_b[1] - w_b[1], v_b[2] - w_b[2]
    V = math.sqrt(ua * ua + va * va + wa * wa)
    if V < V_AERO_MIN:
        # §2: below V ≈ 0.1 m/s take F_a = 0 (CHOICE: strict '<' at 0.1 m/s)
        fa = (0.0, 0.0, 0.0)
    else:
        alpha = math.atan2(wa, ua)
        # CHOICE: β = asin(v_a/V) is defined in the document but no force or
        # moment uses it (no side force, no lateral aero moments), so it is
        # not computed. Lift and drag use the full V^2 (including v_a).
        cl = lift_coefficient(alpha)
        cd = drag_coefficient(alpha, cl)
        qbar_s = 0.5 * RHO * V * V * S
        L = qbar_s * cl
        D = qbar_s * cd
        # F_a = -D v̂_a + L (sin α, 0, -cos α)
        sa, ca = math.sin(alpha), math.cos(alpha)
        fa = (-D * ua / V + L * sa,
              -D * va / V,
              -D * wa / V - L * ca)
    # Aerodynamic moment, §2 (eqs. 45-46 generalised): M_a = r_AC × F_a
    ma = cross(r_ac, fa)

    F = (fg[0] + t_r[0] + t_l[0] + fa[0],
         fg[1] + t_r[1] + t_l[1] + fa[1],
         fg[2] + t_r[2] + t_l[2] + fa[2])
    Mo = (mt[0] + ma[0], mt[1] + ma[1], mt[2] + ma[2])
    return F, Mo


def derivative(state, act, wind_ned, raw_stage_q):
    """§2 equations of motion. state = (p_E[3], v_B[3], q[4], ω_B[3]) as a
    flat 13-tuple."""
    px, py, pz, u, v, w, q0, q1, q2, q3, p, qq, r = state
    q = (q0, q1, q2, q3)
    v_b = (u, v, w)
    om = (p, qq, r)

    R = rot_matrix(q if raw_stage_q else quat_normalise(q))
    F, Mo = forces_moments(R, v_b, act, wind_ned)

    # Translational: m (dv_B/dt + ω × v_B) = F  ->  dv_B/dt = F/m - ω × v_B
    oxv = cross(om, v_b)
    dv = (F[0] / M - oxv[0], F[1] / M - oxv[1], F[2] / M - oxv[2])

    # Rotational (Euler): J dω/dt + ω × (J ω) = M  ->  dω/dt = J^-1 (M - ω × Jω)
    # with J = [[Ixx,0,-Ixz],[0,Iyy,0],[-Ixz,0,Izz]] (§2, assumption 5)
    j_om = (IXX * p - IXZ * r, IYY * qq, -IXZ * p + IZZ * r)
    oxjo = cross(om, j_om)
    rhs = (Mo[0] - oxjo[0], Mo[1] - oxjo[1], Mo[2] - oxjo[2])
    dom = (JINV_XX * rhs[0] + JINV_XZ * rhs[2],
           JINV_YY * rhs[1],
           JINV_XZ * rhs[0] + JINV_ZZ * rhs[2])

    # Attitude kinematics, paper eqs. 50, 61-64: dq/dt = ½ q ⊗ (0, ω)
    qd = quat_mul(q, (0.0, p, qq, r))
    dq = (0.5 * qd[0], 0.5 * qd[1], 0.5 * qd[2], 0.5 * qd[3])

    # Position kinematics, paper eqs. 58-60 inverted: dp_E/dt = R(q) v_B
    dp = mat_vec(R, v_b)

    return dp + dv + dq + dom


def rk4_step(state, dt, act, wind_ned, raw_stage_q):
    """Classical RK4, actuators held over the step; q renormalised after (§2)."""
    k1 = derivative(state, act, wind_ned, raw_stage_q)
    s2 = tuple(x + 0.5 * dt * k for x, k in zip(state, k1))
    k2 = derivative(s2, act, wind_ned, raw_stage_q)
    s3 = tuple(x + 0.5 * dt * k for x, k in zip(state, k2))
    k3 = derivative(s3, act, wind_ned, raw_stage_q)
    s4 = tuple(x + dt * k for x, k in zip(state, k3))
    k4 = derivative(s4, act, wind_ned, raw_stage_q)
    new = [x + dt / 6.0 * (a + 2.0 * b + 2.0 * c + d)
           for x, a, b, c, d in zip(state, k1, k2, k3, k4)]
    qn = quat_normalise(tuple(new[6:10]))
    new[6:10] = qn
    return tuple(new)


# ---------------------------------------------------------------------------
# Mission reading and the run
# ---------------------------------------------------------------------------
def vec(x, n, what):
    if len(x) != n:
        raise SystemExit(f"error: {what} must have {n} elements")
    return tuple(float(e) for e in x)


def load_mission(path, dt):
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    # This model has the V-Skye defaults and 1 ms steps built in: a mission
    # that changes either would be compared against the wrong aircraft.
    # Only the build imperfections may be set in [airframe].
    for table in ("timing", "controller", "phases"):
        if table in doc:
            sys.exit(f"error: mission {path}: [{table}] is not supported by the reference model")
    global THRUST_SCALE, TILT_OFFSET, CG_Y
    af = dict(doc.get("airframe", {}))
    THRUST_SCALE = vec(af.pop("thrust_scale", THRUST_SCALE), 2, "airframe.thrust_scale")
    TILT_OFFSET = tuple(math.radians(x) for x in
                        vec(af.pop("tilt_offset_deg", [0.0, 0.0]), 2, "airframe.tilt_offset_deg"))
    CG_Y = float(af.pop("cg_y_m", CG_Y))
    if af:
        sys.exit(f"error: mission {path}: airframe.{next(iter(af))} is not supported "
                 "by the reference model (only the build imperfections are)")
    duration = float(doc["duration"])
    ini = doc["initial"]
    pos = vec(ini.get("position_ned", [0.0, 0.0, 0.0]), 3, "position_ned")
    vel = vec(ini.get("velocity_body", [0.0, 0.0, 0.0]), 3, "velocity_body")
    rates = vec(ini.get("rates_body", [0.0, 0.0, 0.0]), 3, "rates_body")
    if "quaternion" in ini:
        q = vec(ini["quaternion"], 4, "quaternion")
    elif "euler_deg" in ini:
        e = vec(ini["euler_deg"], 3, "euler_deg")
        q = euler321_to_quat(math.radians(e[0]), math.radians(e[1]), math.radians(e[2]))
    else:
        # CHOICE: default attitude nose down, as the missions README says.
        q = (math.sqrt(0.5), 0.0, -math.sqrt(0.5), 0.0)
    q = quat_normalise(q)
    wind = (0.0, 0.0, 0.0)
    if "wind" in doc and "velocity_ned" in doc["wind"]:
        wind = vec(doc["wind"]["velocity_ned"], 3, "wind.velocity_ned")
    sched = []
    for e in doc.get("actuators", []):
        k = round(float(e["t"]) / dt)
        if abs(k * dt - float(e["t"])) > 1e-9:
            print(f"warning: actuator t={e['t']} is not a multiple of dt; "
                  f"applied at step {k}", file=sys.stderr)
        sched.append((k, (float(e["delta_r"]), float(e["delta_l"]),
                          float(e["lambda_r"]), float(e["lambda_l"]))))
    sched.sort(key=lambda s: s[0])
    if not sched or sched[0][0] > 0:
        # CHOICE: before the first entry, rotors off and untilted.
        print("warning: no actuator entry at t=0; zero actuators until the first",
              file=sys.stderr)
        sched.insert(0, (0, (0.0, 0.0, 0.0, 0.0)))
    return duration, pos + vel + q + rates, wind, sched


def fmt_row(t, s):
    return [repr(t)] + [repr(float(x)) for x in s]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("mission", help="open-loop mission TOML")
    ap.add_argument("--dt", type=float, default=0.001, help="RK4 step (s), default 0.001")
    ap.add_argument("--raw-stage-q", action="store_true",
                    help="build R from the raw (un-normalised) RK4 stage quaternion "
                         "with the homogeneous formula instead of from q/|q|")
    args = ap.parse_args(argv)
    dt = args.dt

    try:
        duration, state, wind, sched = load_mission(args.mission, dt)
    except KeyError as e:
        print(f"error: mission {args.mission}: missing key {e}", file=sys.stderr)
        return 1
    n_steps = round(duration / dt)
    out_every = max(1, round(0.02 / dt))

    w = csv.writer(sys.stdout, lineterminator="\n")
    w.writerow(["t", "x", "y", "z", "u", "v", "w", "q0", "q1", "q2", "q3", "p", "q", "r"])
    w.writerow(fmt_row(0.0, state))

    idx = 0
    for step in range(n_steps):
        # actuator entry in force at the start of this step (held over it)
        while idx + 1 < len(sched) and sched[idx + 1][0] <= step:
            idx += 1
        state = rk4_step(state, dt, sched[idx][1], wind, args.raw_stage_q)
        k = step + 1
        if state[2] > 0.0:
            print(f"error: below the ground (z = {state[2]!r} m > 0) at t = {k * dt!r} s; "
                  "this reference model has no ground contact", file=sys.stderr)
            sys.stdout.flush()
            return 1
        if k % out_every == 0 or k == n_steps:
            w.writerow(fmt_row(k * dt, state))
    return 0


if __name__ == "__main__":
    sys.exit(main())
