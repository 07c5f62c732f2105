#!/usr/bin/env python3
"""Generates models/operator_hand.xml (the operator's hand), models/gesture_booth.xml (a webcam before a
backdrop with distractors and lights) and models/gesture_stage.xml (the two together), for the
parallel-manipulator paper's finger counting, sec. 4. The first two can be included in any scene.

operator_hand.xml is written to be pulled into any scene with <include file="operator_hand.xml"/>
(MuJoCo 2.2.2 merges the included <mujoco> element's children into the including file): it has no
<compiler>, <option> or <default> element, no angle-valued attribute (orientations are quaternions, so
the including file's angle unit does not matter), and every name starts with "operator_".

The hand: a mocap body "operator_hand" (origin at the palm centre; z along the fingers, y the palm
normal, x across the palm towards the thumb) carrying a forearm, the palm and five fingers of capsules.
Every finger has flexion hinges (thumb: a swing about the palm normal and two flexions). Every geom has
contype = conaffinity = 0: the hand touches nothing. All geoms use the material "operator_skin", whose
rgba sim::OperatorHand sets at run time.

Holding the pose while physics steps: every hinge is a stiff joint spring (stiffness K_SPRING) whose rest
angle (mjModel::qpos_spring) sim::OperatorHand sets to the commanded angle, with armature (keeps the
explicit spring stable at 1-2 ms steps), damping (implicit in MuJoCo's Euler integrator) and light
phalanges (density DENSITY): gravity sags a finger by about 1e-4 rad, and no actuator or per-step call is
needed, so including the hand adds no actuator to a scene and its devices keep their indices.

Run from the repository root: python3 models/tools/generate_operator_hand.py
"""
import math
import os

DENSITY = 100.0      # kg/m^3: light phalanges, little gravity torque on the springs
K_SPRING = 20.0      # N m / rad
DAMPING = 1.0        # N m s / rad
ARMATURE = 0.002     # kg m^2

PALM_HALF = (0.041, 0.013, 0.047)   # half sizes x (width 8.2 cm), y (thickness), z (length)
FOREARM_RADIUS = 0.028              # narrower than the palm: the distance-transform maximum stays in the palm
FOREARM_LENGTH = 0.56               # long enough to leave a webcam's image at 0.4-0.8 m

# name, base x, abduction about the palm normal (deg, + towards the thumb; spread as when counting),
# phalanx lengths, radius
FINGERS = [
    ("index", 0.0275, 12.0, (0.045, 0.026, 0.022), 0.0085),
    ("middle", 0.0085, 2.0, (0.050, 0.030, 0.023), 0.0090),
    ("ring", -0.0110, -9.0, (0.046, 0.028, 0.022), 0.0085),
    ("little", -0.0295, -20.0, (0.036, 0.021, 0.020), 0.0075),
]
THUMB_BASE = (0.030, 0.006, -0.040)
THUMB = ((0.045, 0.011), (0.033, 0.0095), (0.027, 0.009))   # metacarpal, proximal, distal: length, radius


def quat_y(deg):
    """Rotation about y by deg (takes +z towards +x for deg > 0)."""
    a = math.radians(deg) / 2
    return f"{math.cos(a):.9g} 0 {math.sin(a):.9g} 0"


def joint(name):
    return (f'<joint name="{name}" type="hinge" axis="-1 0 0" stiffness="{K_SPRING}" damping="{DAMPING}" '
            f'armature="{ARMATURE}" springref="0"/>')


def capsule(name, length, radius):
    return (f'<geom name="{name}" type="capsule" fromto="0 0 0 0 0 {length:.6g}" size="{radius:.6g}" '
            f'material="operator_skin" contype="0" conaffinity="0" density="{DENSITY}"/>')


def finger(name, x, abduction, lengths, radius, indent):
    """A finger as a chain of three bodies; the hinges curl it towards +y (the palm side)."""
    out = [f'{indent}<body name="operator_{name}_1" pos="{x:.6g} 0 {PALM_HALF[2] - 0.003:.6g}" quat="{quat_y(abduction)}">']
    for i, length in enumerate(lengths):
        pad = indent + "  " * (i + 1)
        if i > 0:
            out.append(f'{indent + "  " * i}<body name="operator_{name}_{i + 1}" pos="0 0 {lengths[i - 1]:.6g}">')
        out.append(pad + joint(f"operator_{name}_{i + 1}"))
        out.append(pad + capsule(f"operator_{name}_{i + 1}", length, radius * (1.0 - 0.06 * i)))
    for i in range(len(lengths), 0, -1):
        out.append(f'{indent + "  " * (i - 1)}</body>')
    return out


def thumb(indent):
    """The thumb: a swing about the palm normal at its base (extended: out at 50 deg from the fingers;
    folded: across the palm), then flexions of its proximal and distal phalanges towards +y."""
    (l0, r0), (l1, r1), (l2, r2) = THUMB
    x, y, z = THUMB_BASE
    return [
        f'{indent}<body name="operator_thumb_0" pos="{x} {y + PALM_HALF[1]:.6g} {z}">',
        f'{indent}  <joint name="operator_thumb_0" type="hinge" axis="0 1 0" stiffness="{K_SPRING}" damping="{DAMPING}" armature="{ARMATURE}" springref="0"/>',
        f'{indent}  ' + capsule("operator_thumb_0", l0, r0),
        f'{indent}  <body name="operator_thumb_1" pos="0 0 {l0}">',
        f'{indent}    ' + joint("operator_thumb_1"),
        f'{indent}    ' + capsule("operator_thumb_1", l1, r1),
        f'{indent}    <body name="operator_thumb_2" pos="0 0 {l1}">',
        f'{indent}      ' + joint("operator_thumb_2"),
        f'{indent}      ' + capsule("operator_thumb_2", l2, r2),
        f'{indent}    </body>',
        f'{indent}  </body>',
        f'{indent}</body>',
    ]


def hand_mjcf():
    body = [
        '    <body name="operator_hand" mocap="true" pos="0 0.4 1.2" quat="0.707106781 0.707106781 0 0">',
        f'      <geom name="operator_palm" type="box" size="{PALM_HALF[0]} {PALM_HALF[1]} {PALM_HALF[2]}" '
        f'material="operator_skin" contype="0" conaffinity="0" density="{DENSITY}"/>',
        f'      <geom name="operator_forearm" type="capsule" fromto="0 0 -0.035 0 0 {-0.035 - FOREARM_LENGTH:.6g}" '
        f'size="{FOREARM_RADIUS}" material="operator_skin" contype="0" conaffinity="0" density="{DENSITY}"/>',
    ]
    for f in FINGERS:
        body += finger(*f, indent="      ")
    body += thumb("      ")
    body.append('    </body>')
    return "\n".join([
        '<!-- Generated by models/tools/generate_operator_hand.py; edit the generator, not this file.',
        '     The operator\'s hand for finger counting (parallel-manipulator paper sec. 4): a mocap body',
        '     "operator_hand" with forearm, palm and five capsule fingers on spring-held hinges; touches nothing.',
        '     Include it in any scene: <include file="operator_hand.xml"/>; drive it with sim::OperatorHand. -->',
        '<mujoco model="operator_hand">',
        '  <asset>',
        '    <material name="operator_skin" rgba="0.78 0.57 0.44 1" specular="0.05" shininess="0.2" reflectance="0"/>',
        '  </asset>',
        '  <worldbody>',
        *body,
        '  </worldbody>',
        '</mujoco>',
        '',
    ])


# The booth: a body "gesture_booth" (default 4 m along -y from the origin, away from a rig at the origin)
# holding the webcam at height 1.2 m looking along +y at a backdrop 1.5 m away, the distractors and two
# lights. sim::place_gesture_booth() moves it at run time.
BOOTH_POS = (0.0, -4.0, 0.0)
WEBCAM_HEIGHT = 1.2
BACKDROP_Y = 1.5
DISTRACTORS = 6


def booth_mjcf():
    blobs = []
    for i in range(DISTRACTORS):
        # Flat discs on the backdrop; sim code moves, resizes and recolours them (material per blob).
        x = -0.5 + 0.2 * i
        blobs.append(f'      <geom name="gesture_distractor_{i}" type="cylinder" pos="{x:.3g} {BACKDROP_Y - 0.012:.6g} 1.5" '
                     f'quat="0.707106781 0.707106781 0 0" size="0.02 0.002" material="gesture_distractor_{i}" '
                     'contype="0" conaffinity="0"/>')
    mats = [f'    <material name="gesture_distractor_{i}" rgba="0.8 0.6 0.45 1" specular="0.05" shininess="0.2"/>'
            for i in range(DISTRACTORS)]
    return "\n".join([
        '<!-- Generated by models/tools/generate_operator_hand.py; edit the generator, not this file.',
        '     The gesture booth, includable in any scene (<include file="gesture_booth.xml"/>; no compiler, option or',
        '     default element, quaternions only): a static body "gesture_booth" holding a 640x480 webcam ("webcam",',
        '     60 deg horizontal field of view at fx = 554 px) looking along the body\'s +y at a backdrop 1.5 m away',
        '     (material "gesture_backdrop": a grey checker tinted by its rgba, texture switchable), skin-coloured',
        '     distractor discs on it ("gesture_distractor_<i>", i < ' + str(DISTRACTORS) + ') and two lights. The skin test needs a',
        '     background that is not skin-coloured (a wooden table is), hence a booth of its own. -->',
        '<mujoco model="gesture_booth">',
        '  <asset>',
        '    <texture name="gesture_backdrop" type="2d" builtin="checker" rgb1="1 1 1" rgb2="0.8 0.8 0.8" width="256" height="256"/>',
        '    <material name="gesture_backdrop" texture="gesture_backdrop" texrepeat="8 6" rgba="0.25 0.35 0.6 1" specular="0"/>',
        *mats,
        '  </asset>',
        '  <worldbody>',
        f'    <body name="gesture_booth" pos="{BOOTH_POS[0]} {BOOTH_POS[1]} {BOOTH_POS[2]}">',
        '      <light name="gesture_key" pos="0.5 -0.3 2.2" dir="-0.3 0.6 -0.6" diffuse="0.35 0.35 0.35" specular="0 0 0" castshadow="false"/>',
        '      <light name="gesture_fill" pos="-0.6 0.2 1.6" dir="0.4 0.5 -0.2" diffuse="0.15 0.15 0.15" specular="0 0 0" castshadow="false"/>',
        f'      <camera name="webcam" pos="0 0 {WEBCAM_HEIGHT}" xyaxes="1 0 0 0 0 1" fovy="46.8"/>',
        f'      <geom name="gesture_backdrop" type="plane" pos="0 {BACKDROP_Y} {WEBCAM_HEIGHT}" quat="0.707106781 0.707106781 0 0" '
        'size="1.6 1.2 0.1" material="gesture_backdrop" contype="0" conaffinity="0"/>',
        *blobs,
        '    </body>',
        '  </worldbody>',
        '</mujoco>',
        '',
    ])


def stage_mjcf():
    return "\n".join([
        '<!-- Generated by models/tools/generate_operator_hand.py; edit the generator, not this file.',
        '     The gesture stage: the gesture booth (webcam, backdrop, distractors, lights) and the operator\'s hand,',
        '     nothing else. scenarios/gesture_counting.yaml renders it. -->',
        '<mujoco model="gesture_stage">',
        '  <include file="operator_hand.xml"/>',
        '  <include file="gesture_booth.xml"/>',
        '  <option timestep="0.002" gravity="0 0 -9.81"/>',
        '  <visual><global offwidth="640" offheight="480"/>',
        '    <headlight ambient="0.3 0.3 0.3" diffuse="0.25 0.25 0.25" specular="0 0 0"/></visual>',
        '</mujoco>',
        '',
    ])


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    models = os.path.dirname(here)
    for name, text in (("operator_hand.xml", hand_mjcf()), ("gesture_booth.xml", booth_mjcf()),
                       ("gesture_stage.xml", stage_mjcf())):
        with open(os.path.join(models, name), "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
