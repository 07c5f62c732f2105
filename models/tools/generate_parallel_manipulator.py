#!/usr/bin/env python3
"""Generates models/parallel_manipulator.urdf, models/parallel_manipulator.xml and models/card_table.xml
from one set of numbers.

The rig of the parallel-manipulator paper (sec. 2.1): three rod-less pneumatic cylinders on linear guides
(500 mm stroke) arranged as an inverted pyramid, sliders carrying legs with spherical joints at both ends,
a platform that only translates. Frame: z up, origin at the end-effector's home position (the paper's
(0, 0, 0) mm); axis A at azimuth 90 deg, B at 210 deg, C at 330 deg.

Dimensions were chosen so that the workspace holds the paper's test move (-150, -100, -150) -> (0, 0, 0) mm,
both card centres (about z = -0.3 m) and both place locations with every slider inside 0.05..0.42 m of its
0.5 m stroke and every leg within 22 deg of its guide (well away from the singularity at 90 deg).

Run from the repository root: python3 models/tools/generate_parallel_manipulator.py
"""
import math
import os

# Geometry (metres, radians).
AXES = [("a", 90.0), ("b", 210.0), ("c", 330.0)]
RAIL_TOP_RADIUS = 0.50      # horizontal distance of each guide's upper end from the z axis
RAIL_TOP_HEIGHT = 0.60      # height of the guides' upper ends above the home end-effector point
RAIL_DIP = math.radians(60.0)  # guide inclination below horizontal, pointing down and inward
STROKE = 0.50               # Festo DGC-25-500
LEG_LENGTH = 0.65           # ball centre to ball centre
ANCHOR_RADIUS = 0.05        # platform ball centres, horizontal radius
ANCHOR_HEIGHT = 0.06        # platform ball centres above the end-effector point
# Masses (kg): DGC-25 slider and carriage, carbon leg with ball ends, platform with suction cup.
SLIDER_MASS, LEG_MASS, PLATFORM_MASS = 0.60, 0.08, 0.35
TABLE_HEIGHT = -0.335       # table top, below the cards' paper z (about -0.29 .. -0.32 m)
# The Xtion hanging from the frame on a post, looking down at the card area from 0.64 m (81 deg below
# horizontal). Chosen (see docs/cards.md) so that the image holds the whole card area with the cards'
# extents, the end effector over it and at both of the paper's place targets (100, 200, -150) and
# (-150, -100, -150) mm with >= 15 px to spare, that the platform and the legs at the home pose hide no
# part of the card area, and that a card anywhere in the area spans >= 53 x 75 px (the wider the view
# must be, the smaller the cards; 63 x 88 mm at 0.64 m is about 57 x 80 px).
CAMERA_POS = (0.12, 0.07, 0.135)
CAMERA_TARGET = (0.09, 0.07, TABLE_HEIGHT)

# Poker cards (63 x 88 x 0.6 mm, 1.8 g) with the faces drawn by models/tools/generate_card_faces.cpp.
CARD_RANKS = "KQJ"
CARD_SUITS = "HDSC"
CARD_LABELS = [r + s for s in CARD_SUITS for r in CARD_RANKS]
CARD_SIZE = (0.063, 0.088, 0.0006)   # m: width (body x), length (body y), thickness (body z)
CARD_MASS = 0.0018                   # kg
CARD_FRICTION = (0.5, 0.005, 0.0001) # paper on a wooden table top
# The card area: card centres anywhere in this rectangle of the table (m, manipulator frame) are reached by
# the end effector at the table top with every slider 0.05 m inside its stroke, and seen by the camera.
CARD_AREA = (0.02, 0.14, -0.02, 0.15)  # x_min, x_max, y_min, y_max
# Cards lying on the table in the model file (the paper's sec. 6: king of hearts, king of diamonds, jack
# of spades); scenarios move cards with their free joints. Every other card is parked out of view on a
# shelf under the table. (x, y, yaw in degrees)
CARDS_ON_TABLE = {"KH": (0.04, 0.00, 20.0), "KD": (0.12, 0.02, -10.0), "JS": (0.07, 0.12, 75.0)}
SHELF_HEIGHT = -0.60                 # shelf top, hidden from the camera by the table
# The hand-eye calibration's red marker (paper sec. 5.3): a sphere on top of the platform, above the
# suction cup's centre line, its centre this far above the end-effector point.
MARKER_RADIUS = 0.010
MARKER_POS = (0.065, 0.0375, 0.0)    # on an arm at azimuth 30 deg, outside the platform disc seen from above, at the cup lip level


def rail(phi):
    base = (RAIL_TOP_RADIUS * math.cos(phi), RAIL_TOP_RADIUS * math.sin(phi), RAIL_TOP_HEIGHT)
    axis = (-math.cos(RAIL_DIP) * math.cos(phi), -math.cos(RAIL_DIP) * math.sin(phi), -math.sin(RAIL_DIP))
    anchor = (ANCHOR_RADIUS * math.cos(phi), ANCHOR_RADIUS * math.sin(phi), ANCHOR_HEIGHT)
    return base, axis, anchor


def slider_travel_at(p, base, axis, anchor):
    """Inverse kinematics of one axis, the working branch (slider on the upper side of the leg)."""
    w = [p[k] + anchor[k] - base[k] for k in range(3)]
    uw = sum(axis[k] * w[k] for k in range(3))
    d = uw * uw - sum(x * x for x in w) + LEG_LENGTH ** 2
    return uw - math.sqrt(d)


def fmt(v):
    return " ".join(f"{(0.0 if abs(x) < 1e-12 else x):.9g}" for x in v)


def quat_pointing_minus_z_along(d):
    """Quaternion (w x y z) rotating the body -z axis onto unit vector d."""
    # Rotate (0, 0, -1) onto d: axis = (0,0,-1) x d, angle = acos(-d_z).
    ax = (d[1], -d[0], 0.0)  # (0,0,-1) x d = (0*dz - (-1)*dy, (-1)*dx - 0*dz, 0)
    n = math.hypot(ax[0], ax[1])
    c = max(-1.0, min(1.0, -d[2]))
    angle = math.acos(c)
    if n < 1e-12:
        return (1.0, 0.0, 0.0, 0.0)
    s = math.sin(angle / 2) / n
    return (math.cos(angle / 2), ax[0] * s, ax[1] * s, ax[2] * s)


def urdf():
    out = ['<?xml version="1.0"?>',
           '<!-- Generated by models/tools/generate_parallel_manipulator.py; edit the generator, not this file.',
           '     The tree part of the 3-DOF pneumatic parallel manipulator: base, three prismatic guides with their',
           '     sliders, the platform and its ball-joint anchors. The loops are closed by the legs: leg_<i> (a',
           '     cylinder whose length is the ball-to-ball distance) joins slider_<i>_ball to platform_anchor_<i>.',
           '     The platform only translates (the real legs are parallelograms), so its floating joint carries',
           '     position only. control/ reads this file with urdfdom. -->',
           '<robot name="parallel_manipulator">',
           '  <link name="base_link"/>',
           f'  <link name="platform"><inertial><mass value="{PLATFORM_MASS}"/><inertia ixx="4e-4" iyy="4e-4" izz="6e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>',
           '  <joint name="platform_free" type="floating"><parent link="base_link"/><child link="platform"/></joint>']
    for name, deg in AXES:
        base, axis, anchor = rail(math.radians(deg))
        out += [
            f'  <link name="slider_{name}"><inertial><mass value="{SLIDER_MASS}"/><inertia ixx="5e-4" iyy="5e-4" izz="5e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>',
            f'  <joint name="rail_{name}" type="prismatic"><parent link="base_link"/><child link="slider_{name}"/>',
            f'    <origin xyz="{fmt(base)}" rpy="0 0 0"/><axis xyz="{fmt(axis)}"/>',
            f'    <limit lower="0" upper="{STROKE}" effort="300" velocity="3"/></joint>',
            f'  <link name="slider_{name}_ball"/>',
            f'  <joint name="slider_{name}_ball_joint" type="fixed"><parent link="slider_{name}"/><child link="slider_{name}_ball"/><origin xyz="0 0 0"/></joint>',
            f'  <link name="platform_anchor_{name}"/>',
            f'  <joint name="platform_anchor_{name}_joint" type="fixed"><parent link="platform"/><child link="platform_anchor_{name}"/><origin xyz="{fmt(anchor)}"/></joint>',
            f'  <link name="leg_{name}"><inertial><mass value="{LEG_MASS}"/><inertia ixx="3e-3" iyy="3e-3" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>',
            f'    <collision><geometry><cylinder radius="0.008" length="{LEG_LENGTH}"/></geometry></collision></link>',
            f'  <joint name="leg_{name}_free" type="floating"><parent link="slider_{name}_ball"/><child link="leg_{name}"/></joint>',
        ]
    out.append('</robot>')
    return "\n".join(out) + "\n"


def camera_xyaxes():
    """MuJoCo camera axes (x right, y up in the image) for a camera at CAMERA_POS looking at CAMERA_TARGET."""
    f = [CAMERA_TARGET[k] - CAMERA_POS[k] for k in range(3)]
    n = math.sqrt(sum(x * x for x in f))
    f = [x / n for x in f]
    up = (0.0, 0.0, 1.0)
    x = (f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0])
    n = math.sqrt(sum(v * v for v in x))
    x = [v / n for v in x]
    z = [-v for v in f]
    y = (z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0])
    return list(x) + list(y)


def card_mesh():
    """A slab of the card's size with the face texture on its top (+z) face: image column -> body +x, image
    row (downwards) -> body -y, so the image's top-left corner is at (-w/2, +h/2). The bottom face carries
    the same coordinates (it is never seen); explicit normals keep the top face evenly lit."""
    w, h, t = (c / 2 for c in CARD_SIZE)
    vertex = [(-w, h, t), (w, h, t), (w, -h, t), (-w, -h, t), (-w, h, -t), (w, h, -t), (w, -h, -t), (-w, -h, -t)]
    # MuJoCo's texture coordinate v = 0 is the first (top) row of the PNG.
    texcoord = [(0, 0), (1, 0), (1, 1), (0, 1)] * 2
    normal = [(0, 0, 1)] * 4 + [(0, 0, -1)] * 4
    face = [(0, 3, 2), (0, 2, 1), (4, 5, 6), (4, 6, 7),
            (0, 1, 5), (0, 5, 4), (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7)]
    flat = lambda rows: " ".join(fmt(r) for r in rows)
    return (f'    <mesh name="card_slab" vertex="{flat(vertex)}" normal="{flat(normal)}" '
            f'texcoord="{flat(texcoord)}" face="{" ".join(" ".join(str(i) for i in f) for f in face)}"/>')


def card_parking(index):
    """Parking place of card `index` (0..11) on the shelf under the table: a 4 x 3 grid."""
    return (-0.15 + 0.1 * (index % 4), -0.13 + 0.13 * (index // 4), SHELF_HEIGHT + CARD_SIZE[2] / 2)


def card_bodies():
    w, h, t = (c / 2 for c in CARD_SIZE)
    m = CARD_MASS
    inertia = (m / 12 * (CARD_SIZE[1] ** 2 + CARD_SIZE[2] ** 2), m / 12 * (CARD_SIZE[0] ** 2 + CARD_SIZE[2] ** 2),
               m / 12 * (CARD_SIZE[0] ** 2 + CARD_SIZE[1] ** 2))
    out = []
    for i, label in enumerate(CARD_LABELS):
        if label in CARDS_ON_TABLE:
            x, y, yaw = CARDS_ON_TABLE[label]
            pos = (x, y, TABLE_HEIGHT + t)
        else:
            pos, yaw = card_parking(i), 0.0
        a = math.radians(yaw) / 2
        out += [
            f'    <body name="card_{label}" pos="{fmt(pos)}" quat="{fmt((math.cos(a), 0, 0, math.sin(a)))}">',
            f'      <freejoint name="card_{label}_free"/>',
            f'      <inertial pos="0 0 0" mass="{m:.9g}" diaginertia="{fmt(inertia)}"/>',
            f'      <geom name="card_{label}" type="box" size="{fmt((w, h, t))}" friction="{fmt(CARD_FRICTION)}" group="3" rgba="1 1 1 1"/>',
            f'      <geom name="card_{label}_face" type="mesh" mesh="card_slab" material="card_{label}" contype="0" conaffinity="0"/>',
            '    </body>',
        ]
    return out


def mjcf():
    home = (0.0, 0.0, 0.0)
    bodies, equality, actuators, rails_visual = [], [], [], []
    for name, deg in AXES:
        phi = math.radians(deg)
        base, axis, anchor = rail(phi)
        q_home = slider_travel_at(home, base, axis, anchor)
        c = [base[k] + q_home * axis[k] for k in range(3)]
        tip = [home[k] + anchor[k] for k in range(3)]
        d = [tip[k] - c[k] for k in range(3)]
        n = math.sqrt(sum(x * x for x in d))
        d = [x / n for x in d]
        quat = quat_pointing_minus_z_along(d)
        bottom = [base[k] + STROKE * axis[k] for k in range(3)]
        rails_visual.append(f'    <geom name="guide_{name}" type="capsule" fromto="{fmt(base)} {fmt(bottom)}" size="0.018" material="guide"/>')
        bodies += [
            f'    <!-- axis {name.upper()}: guide from {fmt(base)} along {fmt(axis)}; home travel {q_home:.6f} m -->',
            f'    <body name="slider_{name}" pos="{fmt(c)}">',
            f'      <joint name="rail_{name}" type="slide" axis="{fmt(axis)}" range="{-q_home:.9g} {STROKE - q_home:.9g}" limited="true" damping="0" armature="0"/>',
            f'      <geom name="slider_{name}" type="box" size="0.035 0.035 0.025" mass="{SLIDER_MASS}" material="slider" contype="0" conaffinity="0"/>',
            f'      <body name="leg_{name}" quat="{fmt(quat)}">',
            f'        <joint name="leg_{name}_ball" type="ball" damping="0.001"/>',
            f'        <geom name="leg_{name}" type="capsule" fromto="0 0 0 0 0 {-LEG_LENGTH:.9g}" size="0.008" mass="{LEG_MASS}" material="leg" contype="0" conaffinity="0"/>',
            f'      </body>',
            f'    </body>',
        ]
        equality.append(f'    <connect name="loop_{name}" body1="leg_{name}" body2="platform" anchor="0 0 {-LEG_LENGTH:.9g}" solref="0.002 1" solimp="0.99 0.999 0.001"/>')
        actuators.append(f'    <motor name="cylinder_{name}" joint="rail_{name}" gear="1" ctrllimited="true" ctrlrange="-1000 1000"/>')
    return "\n".join([
        '<!-- Generated by models/tools/generate_parallel_manipulator.py; edit the generator, not this file.',
        '     The 3-DOF pneumatic parallel manipulator of the parallel-manipulator paper. World frame = manipulator',
        '     frame: z up, origin at the end-effector home point. The legs close the loops with connect equality',
        '     constraints; the platform translates only (three slide joints stand for the parallelogram legs).',
        '     The cylinders act through the motor actuators cylinder_<i> (force in N along each guide), set by the',
        '     pneumatic model in sim/. Joint rail_<i> = 0 at the home pose; slider travel = rail_<i> + home travel.',
        '     No cards: card_table.xml adds them (the tracking test runs without their contacts). -->',
        '<mujoco model="parallel_manipulator">',
        '  <compiler angle="radian"/>',
        '  <option timestep="0.001" gravity="0 0 -9.81"/>',
        '  <visual><global offwidth="640" offheight="480"/><quality shadowsize="1024"/></visual>',
        '  <asset>',
        '    <material name="guide" rgba="0.75 0.76 0.78 1"/>',
        '    <material name="slider" rgba="0.15 0.35 0.75 1"/>',
        '    <material name="leg" rgba="0.15 0.15 0.15 1"/>',
        '    <material name="platform" rgba="0.85 0.55 0.15 1"/>',
        '    <material name="table" rgba="0.55 0.45 0.35 1"/>',
        '    <material name="marker" rgba="0.85 0.05 0.05 1" specular="0.2"/>',
        '  </asset>',
        '  <worldbody>',
        '    <light name="key" pos="0.5 -0.8 1.5" dir="-0.3 0.5 -1" diffuse="0.6 0.6 0.6"/>',
        '    <light name="fill" pos="-0.6 0.6 1.4" dir="0.3 -0.3 -1" diffuse="0.3 0.3 0.3"/>',
        f'    <geom name="table_top" type="box" pos="0 0 {TABLE_HEIGHT - 0.02:.9g}" size="0.6 0.6 0.02" material="table"/>',
        *rails_visual,
        f'    <geom name="camera_post" type="cylinder" fromto="{fmt((CAMERA_POS[0], CAMERA_POS[1], CAMERA_POS[2] + 0.03))} {fmt((CAMERA_POS[0], CAMERA_POS[1], 0.75))}" size="0.01" rgba="0.3 0.3 0.3 1" contype="0" conaffinity="0"/>',
        f'    <geom name="xtion_body" type="box" pos="{fmt((CAMERA_POS[0], CAMERA_POS[1], CAMERA_POS[2] + 0.016))}" size="0.09 0.02 0.015" rgba="0.1 0.1 0.1 1" contype="0" conaffinity="0"/>',
        f'    <camera name="xtion" pos="{fmt(CAMERA_POS)}" xyaxes="{fmt(camera_xyaxes())}" fovy="45"/>',
        *bodies,
        '    <body name="platform" pos="0 0 0">',
        '      <joint name="platform_x" type="slide" axis="1 0 0" damping="0"/>',
        '      <joint name="platform_y" type="slide" axis="0 1 0" damping="0"/>',
        '      <joint name="platform_z" type="slide" axis="0 0 1" damping="0"/>',
        f'      <geom name="platform" type="cylinder" pos="0 0 {ANCHOR_HEIGHT:.9g}" size="{ANCHOR_RADIUS + 0.01:.9g} 0.008" mass="{PLATFORM_MASS}" material="platform" contype="0" conaffinity="0"/>',
        f'      <geom name="suction_cup" type="cylinder" pos="0 0 {ANCHOR_HEIGHT / 2:.9g}" size="0.01 {ANCHOR_HEIGHT / 2:.9g}" mass="0.02" rgba="0.2 0.2 0.2 1" contype="0" conaffinity="0"/>',
        f'      <geom name="marker_arm" type="capsule" fromto="0 0 0.03 {fmt(MARKER_POS)}" size="0.003" mass="0.002" rgba="0.2 0.2 0.2 1" contype="0" conaffinity="0"/>',
        f'      <geom name="marker" type="sphere" pos="{fmt(MARKER_POS)}" size="{MARKER_RADIUS}" mass="0.005" material="marker" contype="0" conaffinity="0"/>',
        '      <site name="tcp" pos="0 0 0" size="0.005"/>',
        '    </body>',
        '  </worldbody>',
        '  <equality>',
        *equality,
        '  </equality>',
        '  <actuator>',
        *actuators,
        '  </actuator>',
        '</mujoco>',
    ]) + "\n"


def card_table():
    """The manipulator with the twelve cards: on the table (CARDS_ON_TABLE) or parked on the shelf under it,
    and the suction cup's weld to each. The cards are free bodies in contact with the table, the shelf and
    each other, most of a step's cost, so the arm-only tests load parallel_manipulator.xml instead."""
    return "\n".join([
        '<!-- Generated by models/tools/generate_parallel_manipulator.py; edit the generator, not this file.',
        '     The parallel manipulator (parallel_manipulator.xml) with the poker cards of the card task: card_<label>',
        '     bodies on free joints, their faces drawn by models/tools/generate_card_faces.cpp, the shelf under the',
        '     table where the cards not in play are parked, and the suction cup\'s weld to each card. -->',
        '<mujoco model="card_table">',
        '  <include file="parallel_manipulator.xml"/>',
        '  <asset>',
        card_mesh(),
        *[f'    <texture name="card_{label}" type="2d" file="textures/cards/{label}.png"/>' for label in CARD_LABELS],
        *[f'    <material name="card_{label}" texture="card_{label}" specular="0.1" shininess="0.1"/>' for label in CARD_LABELS],
        '  </asset>',
        '  <worldbody>',
        f'    <geom name="card_shelf" type="box" pos="0 0 {SHELF_HEIGHT - 0.01:.9g}" size="0.3 0.25 0.01" material="table"/>',
        *card_bodies(),
        '  </worldbody>',
        '  <equality>',
        '    <!-- The suction cup holding a card: switched on by sim/ when the cup has sealed on the card\'s face. -->',
        *[f'    <weld name="suction_card_{label}" body1="platform" body2="card_{label}" active="false"/>' for label in CARD_LABELS],
        '  </equality>',
        '</mujoco>',
    ]) + "\n"


if __name__ == "__main__":
    here = os.path.dirname(os.path.abspath(__file__))
    models = os.path.dirname(here)
    with open(os.path.join(models, "parallel_manipulator.urdf"), "w") as f:
        f.write(urdf())
    with open(os.path.join(models, "parallel_manipulator.xml"), "w") as f:
        f.write(mjcf())
    with open(os.path.join(models, "card_table.xml"), "w") as f:
        f.write(card_table())
    print("wrote models/parallel_manipulator.urdf, models/parallel_manipulator.xml and models/card_table.xml")
