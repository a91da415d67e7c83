"""MuJoCo peer of the exo simulator's physics step (bench/benches/physics_mujoco.rs runs it).

Builds the same body as sim/models/exo_wearer.urdf in MJCF, from the URDF itself: the links
merged across fixed joints (the worn exoskeleton's links with their segments), the pelvis on a
planar root (slide x, slide z, hinge y), hips, knees and ankles as hinges with the URDF's limits,
the exoskeleton's damping, Coulomb friction (frictionloss) and the actuator's armature on the
hips and knees, the heel and forefoot contact spheres against a floor plane (MuJoCo's soft
contacts), 1 ms steps. The body stands on the floor held by position actuators on every joint
(the work of a standing hold: contacts, limits, actuators), and `mj_step` runs `steps` times in
C (`nstep`), so the Python interpreter is not in the timing.

Prints one JSON line: {"mujoco": version, "steps": n, "us_per_step": t, "contacts": k}.
Usage: python mujoco_peer.py URDF [STEPS]
"""

import json
import sys
import time
import xml.etree.ElementTree as ET

import mujoco

ARMATURE = 0.0462  # sim/src/body/physics.rs ARMATURE
ACTUATED = {"left_hip", "left_knee", "right_hip", "right_knee"}


def vec(s, default="0 0 0"):
    return [float(x) for x in (s or default).split()]


def main():
    urdf_path = sys.argv[1]
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 20000
    robot = ET.parse(urdf_path).getroot()
    links = {l.get("name"): l for l in robot.findall("link")}
    joints = robot.findall("joint")
    parent_joint = {j.find("child").get("link"): j for j in joints}

    def body_of(name):
        """The link a link merges into across fixed joints, and its offset (no rotations)."""
        off = [0.0, 0.0, 0.0]
        cur = name
        while cur in parent_joint and parent_joint[cur].get("type") == "fixed":
            j = parent_joint[cur]
            o = vec(j.find("origin").get("xyz"))
            off = [a + b for a, b in zip(off, o)]
            cur = j.find("parent").get("link")
        return cur, off

    # Merge masses: mass, COM and the sagittal inertia by the parallel-axis theorem.
    merged = {}
    for name, link in links.items():
        b, off = body_of(name)
        inert = link.find("inertial")
        m = float(inert.find("mass").get("value"))
        c = [a + b_ for a, b_ in zip(off, vec(inert.find("origin").get("xyz")))]
        i = inert.find("inertia")
        merged.setdefault(b, []).append((m, c, [float(i.get(k)) for k in ("ixx", "iyy", "izz")]))
    inertial = {}
    for b, parts in merged.items():
        m = sum(p[0] for p in parts)
        com = [sum(p[0] * p[1][k] for p in parts) / m for k in range(3)]
        diag = [0.0, 0.0, 0.0]
        for pm, pc, pi in parts:
            d = [pc[k] - com[k] for k in range(3)]
            diag[0] += pi[0] + pm * (d[1] ** 2 + d[2] ** 2)
            diag[1] += pi[1] + pm * (d[0] ** 2 + d[2] ** 2)
            diag[2] += pi[2] + pm * (d[0] ** 2 + d[1] ** 2)
        inertial[b] = (m, com, diag)

    children = {}
    for j in joints:
        if j.get("type") != "fixed":
            pb, _ = body_of(j.find("parent").get("link"))
            children.setdefault(pb, []).append(j)

    def body_xml(name, pos, joint_xml):
        m, com, diag = inertial[name]
        out = [f'<body name="{name}" pos="{pos[0]} {pos[1]} {pos[2]}">', joint_xml]
        out.append(
            f'<inertial pos="{com[0]} {com[1]} {com[2]}" mass="{m}" '
            f'diaginertia="{diag[0]} {diag[1]} {diag[2]}"/>'
        )
        for link_name, link in links.items():
            if body_of(link_name)[0] != name:
                continue
            _, off = body_of(link_name)
            for c in link.findall("collision"):
                cname = c.get("name")
                if not (cname.endswith("_heel") or cname.endswith("_toe")):
                    continue
                p = [a + b for a, b in zip(off, vec(c.find("origin").get("xyz")))]
                r = float(c.find("geometry").find("sphere").get("radius"))
                out.append(f'<geom name="{cname}" type="sphere" size="{r}" pos="{p[0]} {p[1]} {p[2]}"/>')
        for j in children.get(name, []):
            child = j.find("child").get("link")
            o = vec(j.find("origin").get("xyz"))
            ax = vec(j.find("axis").get("xyz"))
            lim = j.find("limit")
            dyn = j.find("dynamics")
            jname = j.get("name")
            extra = ""
            if jname in ACTUATED:
                extra = (
                    f' damping="{dyn.get("damping")}" frictionloss="{dyn.get("friction")}"'
                    f' armature="{ARMATURE}"'
                )
            jx = (
                f'<joint name="{jname}" type="hinge" axis="{ax[0]} {ax[1]} {ax[2]}" '
                f'range="{lim.get("lower")} {lim.get("upper")}" limited="true"{extra}/>'
            )
            out.append(body_xml(child, o, jx))
        out.append("</body>")
        return "\n".join(out)

    root = robot.find("link").get("name")
    planar = (
        '<joint name="root_x" type="slide" axis="1 0 0"/>'
        '<joint name="root_z" type="slide" axis="0 0 1"/>'
        '<joint name="root_pitch" type="hinge" axis="0 1 0"/>'
    )
    hinge_names = [j.get("name") for j in joints if j.get("type") != "fixed"]
    actuators = "\n".join(
        f'<position joint="{n}" kp="{1500 if "ankle" not in n else 400}" '
        f'kv="{15 if "ankle" not in n else 2}"/>'
        for n in hinge_names
    ) + '\n<position joint="root_pitch" kp="3000" kv="300"/>'
    mjcf = f"""<mujoco model="exo_wearer">
  <option timestep="0.001" gravity="0 0 -9.81" integrator="implicitfast"/>
  <worldbody>
    <geom name="floor" type="plane" size="50 2 0.1"/>
    {body_xml(root, [0, 0, 0.9275], planar)}
  </worldbody>
  <actuator>
    {actuators}
  </actuator>
</mujoco>"""
    model = mujoco.MjModel.from_xml_string(mjcf)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=2000)  # settle onto the floor
    t0 = time.perf_counter()
    mujoco.mj_step(model, data, nstep=steps)
    dt = time.perf_counter() - t0
    print(
        json.dumps(
            {
                "mujoco": mujoco.__version__,
                "steps": steps,
                "us_per_step": dt / steps * 1e6,
                "contacts": int(data.ncon),
                "mass_kg": float(sum(model.body_mass)),
                "pelvis_z": float(data.qpos[1]) + 0.9275,
            }
        )
    )


if __name__ == "__main__":
    main()
