#!/usr/bin/python3
"""Reference FK and Jacobians of MBot's chain base_link -> left_arm_virtual_endeffector
computed with PyKDL, the library of MBot's original Python controller.

Debian ships PyKDL (python3-pykdl) but no kdl_parser Python module, so the KDL
chain is built here from the URDF exactly as kdl_parser (C++) builds it:

* every URDF joint on the path from root to tip becomes one KDL segment named
  after the child link, whose frame is the joint origin
  (urdfdom turns rpy into a quaternion, KDL turns it back into a matrix);
* revolute and continuous joints become Joint(name, origin.p, origin.M * axis,
  RotAxis), prismatic ones TransAxis, fixed ones Joint(name, Fixed).

Configurations: zero, candle and pregrasp (robots/mbot.yaml), then seeded
random ones, half inside and half outside the joint limits.

Run with Debian's interpreter (python3-pykdl, python3-yaml):
    /usr/bin/python3 tests/pykdl/gen_mbot_fixture.py --output tests/fixtures/pykdl_mbot.json
"""

import argparse
import math
import os
import random
import sys
import xml.etree.ElementTree as ET

import PyKDL as kdl
import yaml

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
URDF = "robots/mbot.urdf"
CONFIG = "robots/mbot.yaml"
ROOT = "base_link"
TIP = "left_arm_virtual_endeffector"
SEED = 20261212
RANDOM_SAMPLES = 47  # + zero, candle, pregrasp = 50


def floats(text, default):
    if text is None:
        return list(default)
    values = [float(v) for v in text.split()]
    if len(values) != 3:
        raise ValueError(f"expected three numbers, got {text!r}")
    return values


def urdf_quaternion(roll, pitch, yaw):
    """urdf::Rotation::setFromRPY (urdfdom_headers), normalised, as (x, y, z, w)."""
    phi, the, psi = roll / 2.0, pitch / 2.0, yaw / 2.0
    x = math.sin(phi) * math.cos(the) * math.cos(psi) - math.cos(phi) * math.sin(the) * math.sin(psi)
    y = math.cos(phi) * math.sin(the) * math.cos(psi) + math.sin(phi) * math.cos(the) * math.sin(psi)
    z = math.cos(phi) * math.cos(the) * math.sin(psi) - math.sin(phi) * math.sin(the) * math.cos(psi)
    w = math.cos(phi) * math.cos(the) * math.cos(psi) + math.sin(phi) * math.sin(the) * math.sin(psi)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    return x / norm, y / norm, z / norm, w / norm


def origin_frame(joint):
    origin = joint.find("origin")
    xyz = floats(origin.get("xyz") if origin is not None else None, (0, 0, 0))
    rpy = floats(origin.get("rpy") if origin is not None else None, (0, 0, 0))
    return kdl.Frame(kdl.Rotation.Quaternion(*urdf_quaternion(*rpy)), kdl.Vector(*xyz))


def build_chain(urdf_path, root, tip):
    """KDL chain root -> tip, and for each movable joint (name, lower, upper)."""
    robot = ET.parse(urdf_path).getroot()
    parent_joint = {}
    for joint in robot.findall("joint"):
        parent_joint[joint.find("child").get("link")] = joint
    path = []
    link = tip
    while link != root:
        if link not in parent_joint:
            raise SystemExit(f"link {tip!r} is not below {root!r} in {urdf_path}")
        joint = parent_joint[link]
        path.append(joint)
        link = joint.find("parent").get("link")
    path.reverse()

    chain = kdl.Chain()
    movable = []
    for joint in path:
        name = joint.get("name")
        kind = joint.get("type")
        frame = origin_frame(joint)
        if kind in ("revolute", "continuous", "prismatic"):
            axis_el = joint.find("axis")
            axis = kdl.Vector(*floats(axis_el.get("xyz") if axis_el is not None else None, (1, 0, 0)))
            joint_type = kdl.Joint.TransAxis if kind == "prismatic" else kdl.Joint.RotAxis
            kdl_joint = kdl.Joint(name, frame.p, frame.M * axis, joint_type)
            if kind == "continuous":
                lower, upper = -math.inf, math.inf
            else:
                limit = joint.find("limit")
                lower, upper = float(limit.get("lower", 0)), float(limit.get("upper", 0))
            movable.append((name, lower, upper))
        elif kind == "fixed":
            kdl_joint = kdl.Joint(name, kdl.Joint.Fixed)
        else:
            raise SystemExit(f"joint {name!r} has type {kind!r}, which this script does not handle")
        chain.addSegment(kdl.Segment(joint.find("child").get("link"), kdl_joint, frame))
    return chain, movable


def configurations(movable):
    with open(os.path.join(REPO, CONFIG)) as f:
        named = yaml.safe_load(f)["configurations"]
    names = [m[0] for m in movable]
    samples = [("zero", [0.0] * len(movable))]
    for label in ("candle", "pregrasp"):
        samples.append((label, [float(named[label][n]) for n in names]))
    rng = random.Random(SEED)
    for k in range(RANDOM_SAMPLES):
        inside = k < RANDOM_SAMPLES // 2
        q = []
        for _, lower, upper in movable:
            if not math.isfinite(lower) or not math.isfinite(upper):
                bound = math.pi if inside else 2 * math.pi
                q.append(rng.uniform(-bound, bound))
            elif inside:
                q.append(rng.uniform(lower, upper))
            else:
                offset = rng.uniform(1e-9, 0.5 * (upper - lower))
                q.append(lower - offset if rng.random() < 0.5 else upper + offset)
        samples.append((f"{'inside' if inside else 'outside'}_{k}", q))
    return samples


def fmt(value):
    """A JSON number with 17 significant digits (round-trips every double)."""
    if not math.isfinite(value):
        raise ValueError(f"non-finite value {value}")
    return "%.17g" % value


def vec(values):
    return "[" + ", ".join(fmt(v) for v in values) + "]"


def generate():
    chain, movable = build_chain(os.path.join(REPO, URDF), ROOT, TIP)
    n = chain.getNrOfJoints()
    fk = kdl.ChainFkSolverPos_recursive(chain)
    jac_solver = kdl.ChainJntToJacSolver(chain)
    lines = [
        "{",
        '  "generator": "tests/pykdl/gen_mbot_fixture.py (PyKDL ChainFkSolverPos_recursive, ChainJntToJacSolver)",',
        f'  "urdf": "{URDF}",',
        f'  "root": "{ROOT}",',
        f'  "tip": "{TIP}",',
        '  "joints": [' + ", ".join(f'"{m[0]}"' for m in movable) + "],",
        '  "samples": [',
    ]
    samples = configurations(movable)
    for index, (label, q) in enumerate(samples):
        q_kdl = kdl.JntArray(n)
        for i, v in enumerate(q):
            q_kdl[i] = v
        frame = kdl.Frame()
        if fk.JntToCart(q_kdl, frame) < 0:
            raise SystemExit(f"JntToCart failed at {label}")
        jac = kdl.Jacobian(n)
        if jac_solver.JntToJac(q_kdl, jac) < 0:
            raise SystemExit(f"JntToJac failed at {label}")
        rotation = ", ".join(vec(frame.M[r, c] for c in range(3)) for r in range(3))
        jacobian = ", ".join(vec(jac[r, c] for c in range(n)) for r in range(6))
        lines += [
            "    {",
            f'      "label": "{label}",',
            f'      "q": {vec(q)},',
            f'      "position": {vec(frame.p[i] for i in range(3))},',
            f'      "rotation": [{rotation}],',
            f'      "jacobian": [{jacobian}]',
            "    }" + ("," if index + 1 < len(samples) else ""),
        ]
    lines += ["  ]", "}"]
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", required=True, help="where to write the JSON fixture")
    args = parser.parse_args()
    text = generate()
    with open(args.output, "w") as f:
        f.write(text)
    print(f"wrote {args.output}", file=sys.stderr)


if __name__ == "__main__":
    main()
