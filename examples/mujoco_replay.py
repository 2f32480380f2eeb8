"""Replay a flathand plan in MuJoCo and measure how far the engine's object strays from the plan.

    python examples/mujoco_replay.py HAND.toml --out DIR [--timestep S] [--plot FILE]

Plans the hand with flathand, builds the MuJoCo model of `Plan.to_mjcf()` (written to DIR/model.xml)
and simulates it from the plan's initial configuration. Every finger joint is driven along the plan
by a position and velocity servo (gains scaled by the joint's mass: natural frequency --frequency,
damping ratio 1) plus the planned joint torque as feed-forward (the `tau…` columns, which already
carry gravity and the planned contact force); a special-hand tip's ball joint is servoed to the
orientation that the plan's roller rates give (ω_tip = q̇_i4 a_i + q̇_i5 b_i, integrated), with the
feed-forward torque I_tip ω̇_tip + t_i × f_i. The object is never driven: it moves only by the
contact forces MuJoCo computes.

Writes DIR/replay.json: `max_position_error_m` and `max_orientation_error_rad` (the object's largest
errors against the plan over the motion, with their times), per contact the force MuJoCo measured
against the planned one (largest and RMS error, smallest normal force, the time contact was lost if
it was), and the model's settings; DIR/replay.csv has the time series. See docs/mujoco.md.
"""

import argparse
import json
import math
import os
import sys

import numpy as np

import flathand

try:
    import mujoco
except ImportError:  # pragma: no cover - the message is the point
    sys.exit("mujoco_replay.py needs the mujoco package: pip install mujoco")


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rotation_exp(w):
    """exp([w]×): rotation by |w| about w (Rodrigues)."""
    angle = np.linalg.norm(w)
    if angle < 1e-15:
        return np.eye(3) + skew(w)
    k = skew(w / angle)
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def rotation_log(r):
    """The rotation vector of r (angle times unit axis)."""
    cos = max(-1.0, min(1.0, 0.5 * (np.trace(r) - 1.0)))
    angle = math.acos(cos)
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-9:
        return 0.5 * v
    if math.pi - angle < 1e-6:  # near π: the axis from the symmetric part
        axis = np.sqrt(np.maximum(0.0, (np.diag(r) + 1.0) / 2.0))
        axis *= np.sign(v + (v == 0))
        return angle * axis / np.linalg.norm(axis)
    return angle / (2.0 * math.sin(angle)) * v


def rpy_matrix(phi, theta, psi):
    """Ω = R_z(φ) R_y(θ) R_x(ψ), (79) of the paper (docs/output-contract.md)."""
    cz, sz, cy, sy, cx, sx = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1.0]])
    ry = np.array([[cy, 0, sy], [0, 1.0, 0], [-sy, 0, cy]])
    rx = np.array([[1.0, 0, 0], [0, cx, -sx], [0, sx, cx]])
    return rz @ ry @ rx


class Reference:
    """The plan's columns as functions of time (linear interpolation between its samples)."""

    def __init__(self, plan):
        self.columns = plan.trajectory
        self.t = self.columns["t"]

    def __call__(self, name, t):
        return float(np.interp(t, self.t, self.columns[name]))


def replay(hand, out, timestep=None, frequency=50.0, plot=None, friction=None):
    """Plans `hand`, replays the plan in MuJoCo and writes out/replay.json; returns its dict."""
    plan = flathand.plan(hand)
    structure = plan.structure
    if structure not in ("special_hand", "planar_disc"):
        raise ValueError(f"{structure} plans have no forces to replay (special_hand, planar_disc)")
    os.makedirs(out, exist_ok=True)
    xml = plan.to_mjcf()
    with open(os.path.join(out, "model.xml"), "w") as f:
        f.write(xml)
    model = mujoco.MjModel.from_xml_string(xml)
    if timestep is not None:
        model.opt.timestep = timestep
    if friction is not None:  # the engine's μ instead of the plan's (docs/mujoco.md)
        model.geom_friction[:, 0] = friction
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)

    ref = Reference(plan)
    spatial = structure == "special_hand"
    fingers = len(plan.hand["fingers"])
    joints_per_finger = 3 if spatial else 2
    axes = "xyz" if spatial else "xz"
    gravity = 9.81

    # slide joints: name, qpos and dof address, the mass the joint moves (servo gains)
    slides = []
    for i in range(1, fingers + 1):
        finger = plan.hand["fingers"][i - 1]
        masses = list(finger["segment_masses"]) + ([finger["tip_mass"]] if spatial else [])
        for j in range(1, joints_per_finger + 1):
            joint = model.joint(f"q{i}_{j}")
            moved = sum(masses[j - 1:]) if spatial else (sum(masses) if j == 1 else masses[1])
            slides.append((f"q{i}_{j}", joint.qposadr[0], joint.dofadr[0], moved,
                           model.actuator(f"tau{i}_{j}").id))
    wn = 2.0 * math.pi * frequency

    tips = []
    if spatial:
        for i in range(1, fingers + 1):
            finger = plan.hand["fingers"][i - 1]
            joint = model.joint(f"tip{i}")
            a, b = (np.array(v, dtype=float) for v in finger["roller_axes"])
            tips.append(dict(i=i, dof=joint.dofadr[0], body=model.body(f"tip{i}").id,
                             a=a, b=b, inertia=finger["tip_inertia"], radius=finger["tip_radius"],
                             orientation=np.eye(3)))
        object_body = model.body("object").id
    object_geom = model.geom("object").id
    tip_geoms = {model.geom(f"tip{i}").id: i for i in range(1, fingers + 1)}
    mass = plan.hand["object"]["mass"]

    start, end = float(ref.t[0]), float(ref.t[-1])
    dt = model.opt.timestep
    steps = int(round((end - start) / dt))
    record_every = max(1, int(round((ref.t[1] - ref.t[0]) / dt)))
    rows = []
    contact_lost = {i: None for i in range(1, fingers + 1)}
    had_contact = {i: False for i in range(1, fingers + 1)}
    force6 = np.zeros(6)

    for step in range(steps + 1):
        t = start + step * dt
        # --- record the object against the plan, and the contact forces (at the plan's samples)
        if step % record_every == 0:
            measured = {i: np.zeros(3) for i in range(1, fingers + 1)}
            touching = set()
            for k in range(data.ncon):
                contact = data.contact[k]
                g1, g2 = contact.geom1, contact.geom2
                if object_geom not in (g1, g2):
                    continue
                finger = tip_geoms.get(g2 if g1 == object_geom else g1)
                if finger is None:
                    continue
                mujoco.mj_contactForce(model, data, k, force6)
                world = contact.frame.reshape(3, 3).T @ force6[:3]  # force of geom1 on geom2
                measured[finger] += world if g2 == object_geom else -world
                if force6[0] > 0.0:
                    touching.add(finger)
            for i in range(1, fingers + 1):
                if i in touching:
                    had_contact[i] = True
                elif had_contact[i] and contact_lost[i] is None:
                    contact_lost[i] = t
            if spatial:
                position = data.xpos[object_body].copy()
                planned = np.array([ref(f"{a}_o", t) for a in "xyz"])
                rotation = data.xmat[object_body].reshape(3, 3)
                omega_plan = rpy_matrix(ref("phi", t), ref("theta", t), ref("psi", t))
                orientation_error = float(np.linalg.norm(rotation_log(omega_plan.T @ rotation)))
            else:
                position = np.array([data.qpos[model.joint("x_o").qposadr[0]],
                                     data.qpos[model.joint("z_o").qposadr[0]]])
                planned = np.array([ref("x_o", t), ref("z_o", t)])
                orientation_error = abs(data.qpos[model.joint("phi_o").qposadr[0]]
                                        - ref("phi_o", t))
            row = {"t": t, "position_error_m": float(np.linalg.norm(position - planned)),
                   "orientation_error_rad": orientation_error}
            total_measured, total_planned = 0.0, 0.0
            for i in range(1, fingers + 1):
                plan_force = np.array([ref(f"f{i}_{a}", t) for a in axes])
                normal = np.array([ref(f"n{i}_{a}", t) for a in axes])
                got = measured[i] if spatial else measured[i][[0, 2]]
                row[f"f{i}_measured_normal_N"] = float(got @ normal)
                row[f"f{i}_planned_normal_N"] = float(plan_force @ normal)
                row[f"f{i}_error_N"] = float(np.linalg.norm(got - plan_force))
                total_measured, total_planned = total_measured + got, total_planned + plan_force
            # the sum of the contact forces is fixed by the object's motion (Newton); how it is
            # shared between the fingers (the internal forces) is not, for the plan or MuJoCo
            row["total_force_error_N"] = float(np.linalg.norm(total_measured - total_planned))
            rows.append(row)
        if step == steps:
            break
        # --- drive the fingers: servo + planned torque
        for name, qadr, dadr, moved, actuator in slides:
            kp, kv = moved * wn * wn, 2.0 * moved * wn
            data.ctrl[actuator] = (ref("tau" + name[1:], t)
                                   + kp * (ref(name, t) - data.qpos[qadr])
                                   + kv * (ref(name + "_dot", t) - data.qvel[dadr]))
        for tip in tips:
            i = tip["i"]
            rates = [ref(f"q{i}_{j}_dot", t) for j in (4, 5)]
            accels = [ref(f"q{i}_{j}_ddot", t) for j in (4, 5)]
            omega_ref = rates[0] * tip["a"] + rates[1] * tip["b"]
            alpha_ref = accels[0] * tip["a"] + accels[1] * tip["b"]
            normal = np.array([ref(f"n{i}_{a}", t) for a in "xyz"])
            force = np.array([ref(f"f{i}_{a}", t) for a in "xyz"])
            arm = tip["radius"] * normal  # t_i = c_i − d_i = r n_i
            feed_forward = tip["inertia"] * alpha_ref + np.cross(arm, force)
            rotation = data.xmat[tip["body"]].reshape(3, 3)
            omega = rotation @ data.qvel[tip["dof"]:tip["dof"] + 3]  # ball dofs: body frame
            inertia = tip["inertia"]
            torque = (feed_forward
                      + inertia * wn * wn * rotation_log(tip["orientation"] @ rotation.T)
                      + 2.0 * inertia * wn * (omega_ref - omega))
            data.qfrc_applied[tip["dof"]:tip["dof"] + 3] = rotation.T @ torque
            # the reference orientation, advanced over the step by the plan's ω_tip (fixed axes)
            tip["orientation"] = rotation_exp(omega_ref * dt) @ tip["orientation"]
        mujoco.mj_step(model, data)

    times = np.array([r["t"] for r in rows])
    position_error = np.array([r["position_error_m"] for r in rows])
    orientation_error = np.array([r["orientation_error_rad"] for r in rows])
    # the force statistics leave out the first sample (t = t_I, before the first step): the model
    # starts at zero penetration, where MuJoCo's contacts carry no force yet
    forces = rows[1:]
    force_times = times[1:]
    contacts = []
    for i in range(1, fingers + 1):
        error = np.array([r[f"f{i}_error_N"] for r in forces])
        measured_normal = np.array([r[f"f{i}_measured_normal_N"] for r in forces])
        planned_normal = np.array([r[f"f{i}_planned_normal_N"] for r in forces])
        contacts.append({
            "contact": i,
            "max_force_error_N": float(error.max()),
            "max_force_error_at_s": float(force_times[error.argmax()]),
            "rms_force_error_N": float(np.sqrt(np.mean(error ** 2))),
            "planned_min_normal_force_N": float(planned_normal.min()),
            "measured_min_normal_force_N": float(measured_normal.min()),
            "planned_max_normal_force_N": float(planned_normal.max()),
            "measured_max_normal_force_N": float(measured_normal.max()),
            "contact_lost_at_s": contact_lost[i],
            "samples_without_force": int(np.sum(measured_normal <= 0.0)),
        })
    beyond = np.nonzero(position_error > 1e-3)[0]
    total_error = np.array([r["total_force_error_N"] for r in forces])
    result = {
        "hand": str(hand) if not isinstance(hand, dict) else "<dict>",
        "structure": structure,
        "force_method": plan.hand["forces"]["method"],
        "friction": plan.hand["forces"].get("friction"),
        "engine_friction": float(model.geom_friction[object_geom, 0]),
        "timestep_s": dt,
        "steps": steps,
        "servo_frequency_hz": frequency,
        "max_position_error_m": float(position_error.max()),
        "max_position_error_at_s": float(times[position_error.argmax()]),
        "final_position_error_m": float(position_error[-1]),
        "position_error_above_1mm_from_s": float(times[beyond[0]]) if len(beyond) else None,
        "max_orientation_error_rad": float(orientation_error.max()),
        "max_orientation_error_at_s": float(times[orientation_error.argmax()]),
        "final_orientation_error_rad": float(orientation_error[-1]),
        "max_total_force_error_N": float(total_error.max()),
        "rms_total_force_error_N": float(np.sqrt(np.mean(total_error ** 2))),
        "object_weight_N": mass * gravity,
        "contacts": contacts,
        "model": {"solref": [float(x) for x in model.geom_solref[object_geom]],
                  "solimp": [float(x) for x in model.geom_solimp[object_geom]],
                  "cone": "elliptic", "impratio": float(model.opt.impratio),
                  "integrator": "implicitfast", "mujoco": mujoco.__version__},
    }
    with open(os.path.join(out, "replay.json"), "w") as f:
        json.dump(result, f, indent=2)
    with open(os.path.join(out, "replay.csv"), "w") as f:
        names = list(rows[0])
        f.write(",".join(names) + "\n")
        for r in rows:
            f.write(",".join(repr(float(r[n])) for n in names) + "\n")
    if plot:
        draw(rows, fingers, plot, f"{structure} ({result['force_method']})")
    return result


def draw(rows, fingers, path, title):
    """Position and orientation errors and the normal forces, planned against measured."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.array([r["t"] for r in rows])
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    top.plot(t, 1e3 * np.array([r["position_error_m"] for r in rows]), label="position error (mm)")
    top.plot(t, np.degrees([r["orientation_error_rad"] for r in rows]),
             label="orientation error (deg)")
    top.set_title(f"MuJoCo replay of {title}")
    top.legend()
    top.grid(alpha=0.3)
    for i in range(1, fingers + 1):
        line, = bottom.plot(t, [r[f"f{i}_planned_normal_N"] for r in rows], "--",
                            label=f"f{i}·n{i} planned")
        bottom.plot(t, [r[f"f{i}_measured_normal_N"] for r in rows], color=line.get_color(),
                    label=f"f{i}·n{i} MuJoCo")
    bottom.set_xlabel("t (s)")
    bottom.set_ylabel("normal force (N)")
    bottom.legend(ncol=2, fontsize="small")
    bottom.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("hand", help="a hand file (special_hand or planar_disc)")
    parser.add_argument("--out", required=True, help="directory for model.xml and replay.json")
    parser.add_argument("--timestep", type=float, default=None,
                        help="simulation time step, s (default: the model's)")
    parser.add_argument("--frequency", type=float, default=50.0,
                        help="natural frequency of the joint servos, Hz")
    parser.add_argument("--friction", type=float, default=None,
                        help="the engine's friction coefficient instead of the plan's")
    parser.add_argument("--plot", default=None, help="draw the errors into this PNG (matplotlib)")
    args = parser.parse_args()
    try:
        result = replay(args.hand, args.out, args.timestep, args.frequency, args.plot,
                        args.friction)
    except (ValueError, OSError, flathand.VerificationError) as error:
        print(f"mujoco_replay: error: {error}", file=sys.stderr)
        return 2
    print(f"max position error {1e3 * result['max_position_error_m']:.4f} mm at "
          f"t = {result['max_position_error_at_s']:.3f} s; max orientation error "
          f"{math.degrees(result['max_orientation_error_rad']):.4f}° at "
          f"t = {result['max_orientation_error_at_s']:.3f} s")
    for c in result["contacts"]:
        lost = f", contact lost at t = {c['contact_lost_at_s']:.3f} s" if c["contact_lost_at_s"] \
            is not None else ""
        print(f"contact {c['contact']}: max |f − f_plan| = {c['max_force_error_N']:.4f} N "
              f"(rms {c['rms_force_error_N']:.4f}), normal force planned min "
              f"{c['planned_min_normal_force_N']:.3f} N, MuJoCo min "
              f"{c['measured_min_normal_force_N']:.3f} N{lost}")
    print(f"wrote {os.path.join(args.out, 'replay.json')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
