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
import struct
import zlib

DENSITY = 100.0      # kg/m^3: light phalanges, little gravity torque on the springs
K_SPRING = 20.0      # N m / rad
DAMPING = 1.0        # N m s / rad
ARMATURE = 0.002     # kg m^2
HIDDEN_GROUP = 3     # the capsules' geom group: mjv_defaultOption draws groups 0-2 only; the skins are drawn

PALM_HALF = (0.041, 0.013, 0.047)   # half sizes x (width 8.2 cm), y (thickness), z (length)
FOREARM_RADIUS = 0.028              # narrower than the palm: the distance-transform maximum stays in the palm
FOREARM_LENGTH = 0.56               # long enough to leave a webcam's image at 0.4-0.8 m

# name, base x, abduction about the palm normal (deg, + towards the thumb; spread as when counting),
# phalanx lengths, radius. Spread and lengths measured on the real photos of hands_plain_wall/ with the
# perception's own geometry (docs/gesture.md, "The hand against the real photos"): there the directions
# of neighbouring fingers' F_R components from the palm centre differ by 20 / 21 / 23.5 deg (median,
# index-middle, middle-ring, ring-little) and the fingers stick out of R_p2 by 2.8 / 3.0 / 2.9 / 2.4
# finger widths W / 4; the earlier hand (abduction 12 / 2 / -9 / -20 deg, 16 % longer phalanges) gave
# 15 / 15 / 15 deg and 3.6 / 3.9 / 3.6 / 2.95.
FINGERS = [
    ("index", 0.0275, 20.0, (0.036, 0.021, 0.018), 0.0106),
    ("middle", 0.0085, 2.0, (0.040, 0.024, 0.019), 0.0110),
    ("ring", -0.0110, -15.0, (0.038, 0.023, 0.018), 0.0104),
    ("little", -0.0295, -32.0, (0.040, 0.023, 0.021), 0.0096),
]
THUMB_BASE = (0.030, 0.006, -0.040)
THUMB = ((0.045, 0.0130), (0.033, 0.0118), (0.027, 0.0110))   # metacarpal, proximal, distal: length, radius


def quat_y(deg):
    """Rotation about y by deg (takes +z towards +x for deg > 0)."""
    a = math.radians(deg) / 2
    return f"{math.cos(a):.9g} 0 {math.sin(a):.9g} 0"


def joint(name):
    return (f'<joint name="{name}" type="hinge" axis="-1 0 0" stiffness="{K_SPRING}" damping="{DAMPING}" '
            f'armature="{ARMATURE}" springref="0"/>')


def capsule(name, length, radius):
    return (f'<geom name="{name}" type="capsule" fromto="0 0 0 0 0 {length:.6g}" size="{radius:.6g}" '
            f'material="operator_skin" contype="0" conaffinity="0" group="{HIDDEN_GROUP}" density="{DENSITY}"/>')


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


# ---------------------------------------------------------------------------------------------------
# The skin: a mesh of real shape over the bones (MuJoCo 2.2.2 <asset><skin>), generated from a signed
# distance field (rounded tapered palm, knuckles, thenar and hypothenar, tapered phalanges with joint
# bulges, the thumb on its own axis from the palm's side, wrist and forearm) by naive surface nets, in
# a bind pose of the bones (fingers straight, thumb swung out as when extended). Each vertex is bound
# to the bones nearest it (exponential in the distance to each bone's own primitives), texture
# coordinates run across the hand (s, bind-pose x) and along each finger chain (t: wrist 0, knuckles
# 0.5, fingertips 1, the finger joints at fixed rows), so the creases of the texture sit on the joints.
# Nails and the sleeve are skins of their own (own materials, so sim::OperatorHand can colour them).

def v_add(a, b): return (a[0] + b[0], a[1] + b[1], a[2] + b[2])
def v_sub(a, b): return (a[0] - b[0], a[1] - b[1], a[2] - b[2])
def v_mul(a, s): return (a[0] * s, a[1] * s, a[2] * s)
def v_dot(a, b): return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
def v_len(a): return math.sqrt(v_dot(a, a))
def v_cross(a, b): return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def m_rot(axis, angle):
    """Rotation matrix (rows) about a unit axis."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    t = 1 - c
    return ((t * x * x + c, t * x * y - s * z, t * x * z + s * y),
            (t * x * y + s * z, t * y * y + c, t * y * z - s * x),
            (t * x * z - s * y, t * y * z + s * x, t * z * z + c))


def m_mul(a, b): return tuple(tuple(sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)) for i in range(3))
def m_vec(a, v): return tuple(a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2] for i in range(3))
def m_tvec(a, v): return tuple(a[0][i] * v[0] + a[1][i] * v[1] + a[2][i] * v[2] for i in range(3))


def m_quat(m):
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    tr = m[0][0] + m[1][1] + m[2][2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = (0.25 * s, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s)
    elif m[0][0] > m[1][1] and m[0][0] > m[2][2]:
        s = math.sqrt(1.0 + m[0][0] - m[1][1] - m[2][2]) * 2
        q = ((m[2][1] - m[1][2]) / s, 0.25 * s, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s)
    elif m[1][1] > m[2][2]:
        s = math.sqrt(1.0 + m[1][1] - m[0][0] - m[2][2]) * 2
        q = ((m[0][2] - m[2][0]) / s, (m[0][1] + m[1][0]) / s, 0.25 * s, (m[1][2] + m[2][1]) / s)
    else:
        s = math.sqrt(1.0 + m[2][2] - m[0][0] - m[1][1]) * 2
        q = ((m[1][0] - m[0][1]) / s, (m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, 0.25 * s)
    return q


IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
BIND_THUMB_SWING = 0.87      # rad: the thumb's bind pose is its extended pose (sim::OperatorHand kThumbExtended)
T_FINGER_JOINTS = (0.0, 0.42, 0.72, 1.0)   # texture t within the finger band at MCP, PIP, DIP, tip


def bone_frames():
    """Bind pose of every bone in the hand frame: name -> (position, rotation matrix, along-axis length)."""
    frames = {"operator_hand": ((0.0, 0.0, 0.0), IDENTITY, 0.0)}
    for name, x, abduction, lengths, _radius in FINGERS:
        p, r = (x, 0.0, PALM_HALF[2] - 0.003), m_rot((0, 1, 0), math.radians(abduction))
        for i, length in enumerate(lengths):
            frames[f"operator_{name}_{i + 1}"] = (p, r, length)
            p = v_add(p, m_vec(r, (0, 0, length)))
    p = (THUMB_BASE[0], THUMB_BASE[1] + PALM_HALF[1], THUMB_BASE[2])
    r = m_rot((0, 1, 0), BIND_THUMB_SWING)
    for i, (length, _radius) in enumerate(THUMB):
        frames[f"operator_thumb_{i}"] = (p, r, length)
        p = v_add(p, m_vec(r, (0, 0, length)))
    return frames


def smin(a, b, k):
    """Polynomial smooth minimum (fillet of radius about k)."""
    h = max(k - abs(a - b), 0.0) / k
    return min(a, b) - h * h * k * 0.25


def sd_cone(p, a, b, ra, rb, flat=1.0):
    """Tapered capsule from a (radius ra) to b (radius rb); `flat` < 1 flattens it along y."""
    ab = v_sub(b, a)
    ap = v_sub(p, a)
    ap = (ap[0], ap[1] / flat, ap[2])
    ab = (ab[0], ab[1] / flat, ab[2])
    t = max(0.0, min(1.0, v_dot(ap, ab) / v_dot(ab, ab)))
    return v_len(v_sub(ap, v_mul(ab, t))) - (ra + (rb - ra) * t)


def sd_ellipsoid(p, c, r):
    q = ((p[0] - c[0]) / r[0], (p[1] - c[1]) / r[1], (p[2] - c[2]) / r[2])
    return (v_len(q) - 1.0) * min(r)


def sd_palm(p):
    """Rounded, tapered palm slab: 8.2 cm across at the knuckles, 6.8 cm at the wrist, domed."""
    x, y, z = p
    zc, hz = -0.002, 0.046
    w = max(0.0, min(1.0, (z + 0.048) / 0.078))
    hx = 0.034 + (PALM_HALF[0] - 0.034) * w
    rr = 0.010
    hy = 0.0145 - 0.004 * min(1.0, (x / hx) ** 2)
    q = (abs(x) - (hx - rr), abs(y - 0.001) - (hy - rr), abs(z - zc) - (hz - rr))
    outside = v_len((max(q[0], 0.0), max(q[1], 0.0), max(q[2], 0.0)))
    return outside + min(max(q[0], q[1], q[2]), 0.0) - rr


def sd_forearm(p):
    """Wrist and forearm: an elliptical tube from inside the palm's base down into the sleeve."""
    x, y, z = p
    zt, zb = -0.040, -0.175
    t = max(0.0, min(1.0, (zt - z) / (zt - zb)))
    ax, ay = 0.0265 + 0.006 * t, 0.0185 + 0.006 * t
    radial = (math.sqrt((x / ax) ** 2 + ((y + 0.001) / ay) ** 2) - 1.0) * min(ax, ay)
    return max(radial, zb - z, z + 0.020)


class HandShape:
    """The hand's signed distance field in the bind pose, and each bone's own distance."""

    def __init__(self):
        self.frames = bone_frames()
        self.fingers = []   # per finger: list of (bone, a, b, ra, rb); joint bulges
        for name, x, _abd, lengths, radius in FINGERS:
            taper = ((1.10, 1.02), (1.00, 0.94), (0.92, 0.84))   # skin radius / capsule radius, base and end
            segs, bulges = [], []
            for i in range(3):
                bone = f"operator_{name}_{i + 1}"
                p, r, length = self.frames[bone]
                end = length + (0.35 * radius if i == 2 else 0.0)
                a, b = p, v_add(p, m_vec(r, (0, 0, end)))
                segs.append((bone, a, b, radius * taper[i][0], radius * taper[i][1]))
                if i > 0:
                    bulges.append((a, radius * (1.03 if i == 1 else 0.95)))
            self.fingers.append((segs, bulges, radius))
        segs = []
        thumb_taper = ((1.25, 1.12), (1.12, 1.06), (1.06, 0.92))
        for i, (length, radius) in enumerate(THUMB):
            bone = f"operator_thumb_{i}"
            p, r, _ = self.frames[bone]
            end = length + (0.35 * radius if i == 2 else 0.0)
            start = 0.012 if i == 0 else 0.0   # the metacarpal's base is buried in the thenar
            segs.append((bone, v_add(p, m_vec(r, (0, 0, start))), v_add(p, m_vec(r, (0, 0, end))),
                         radius * thumb_taper[i][0], radius * thumb_taper[i][1]))
        self.thumb = segs
        # Metacarpal heads (the knuckles), on the back of the hand (-y) at each finger's base.
        self.knuckles = [((x, -0.0045, PALM_HALF[2] - 0.007), radius + 0.0012) for _n, x, _a, _l, radius in FINGERS]

    def palm_core(self, p):
        d = sd_palm(p)
        for c, r in self.knuckles:
            d = smin(d, v_len(v_sub(p, c)) - r, 0.008)
        d = smin(d, sd_ellipsoid(p, (0.021, 0.0085, -0.021), (0.019, 0.0105, 0.027)), 0.012)   # thenar
        d = smin(d, sd_ellipsoid(p, (-0.027, 0.0065, -0.014), (0.013, 0.0085, 0.029)), 0.010)  # hypothenar
        return smin(d, sd_forearm(p), 0.014)

    @staticmethod
    def chain(p, segs, bulges, flat):
        d = 1e9
        for _bone, a, b, ra, rb in segs:
            d = smin(d, sd_cone(p, a, b, ra, rb, flat), 0.003)
        for c, r in bulges:
            d = smin(d, v_len(v_sub(p, c)) - r, 0.003)
        return d

    def sdf(self, p):
        palm = self.palm_core(p)
        d = 1e9
        for segs, bulges, radius in self.fingers:
            # Cheap reject: far from this finger's segment bounds.
            f = self.chain(p, segs, bulges, 0.88)
            d = min(d, smin(palm, f, 0.007))
        thumb = smin(self.chain(p, self.thumb, [], 0.92), self.web(p), 0.010)
        return min(d, smin(palm, thumb, 0.022))

    def web(self, p):
        """The web between thumb and index: a flat cone from the thumb's metacarpal head towards the index's base."""
        pos, rot, length = self.frames["operator_thumb_1"]
        a = v_add(pos, m_vec(rot, (0, 0, 0.006)))
        b = (FINGERS[0][1] - 0.002, 0.002, PALM_HALF[2] - 0.018)
        return sd_cone(p, a, b, 0.0085, 0.007, 0.55)

    def bone_distances(self, p):
        """Distance from p to each bone's own primitives: bone -> metres."""
        out = {"operator_hand": self.palm_core(p)}
        for segs, _b, _r in self.fingers:
            for bone, a, b, ra, rb in segs:
                out[bone] = sd_cone(p, a, b, ra, rb, 0.88)
        for bone, a, b, ra, rb in self.thumb:
            out[bone] = sd_cone(p, a, b, ra, rb, 0.92)
        return out

    def along(self, bone, p):
        """Texture t of point p on `bone`."""
        pos, rot, length = self.frames[bone]
        if bone == "operator_hand":
            return 0.5 * max(0.0, min(1.0, (p[2] + 0.175) / (PALM_HALF[2] - 0.003 + 0.175)))
        local = m_tvec(rot, v_sub(p, pos))
        u = max(0.0, min(1.0, local[2] / length))
        i = int(bone[-1])
        if bone.startswith("operator_thumb"):
            rows = ((0.30, 0.49), (0.5 + 0.5 * 0.42, 0.5 + 0.5 * 0.72), (0.5 + 0.5 * 0.72, 0.97))[i]
        else:
            rows = (0.5 + 0.5 * T_FINGER_JOINTS[i - 1], 0.5 + 0.5 * T_FINGER_JOINTS[i] * (0.97 if i == 3 else 1.0))
        return rows[0] + (rows[1] - rows[0]) * u


GRID_STEP = 0.0024      # m: surface-net cell (about 3 px at 0.4 m before the webcam)
BOUNDS = ((-0.098, 0.122), (-0.032, 0.036), (-0.185, 0.162))   # the spread little finger's tip reaches x = -0.08
BLEND_SIGMA = 0.0022     # m: bone weights fall by 1/e per this much extra distance
WEIGHT_MIN = 0.03


def surface_net(f, step, bounds):
    """Naive surface nets of the zero level set of f over a grid: (vertices, quads as index 4-tuples
    with the outward orientation). Fine samples only near the surface (a coarse grid first)."""
    n = [int(math.ceil((hi - lo) / step)) + 1 for lo, hi in bounds]
    origin = [lo for lo, _hi in bounds]
    coarse = 4
    # Coarse pass: which coarse cells can hold the surface.
    nc = [(k + coarse - 1) // coarse + 1 for k in n]
    cval = {}
    for i in range(nc[0]):
        for j in range(nc[1]):
            for k in range(nc[2]):
                p = (origin[0] + i * coarse * step, origin[1] + j * coarse * step, origin[2] + k * coarse * step)
                cval[(i, j, k)] = f(p)
    near = 1.8 * coarse * step
    values = {}

    def val(i, j, k):
        key = (i, j, k)
        v = values.get(key)
        if v is None:
            ci, cj, ck = i // coarse, j // coarse, k // coarse
            c = cval.get((ci, cj, ck), 1.0)
            if abs(c) > near:
                v = c
            else:
                v = f((origin[0] + i * step, origin[1] + j * step, origin[2] + k * step))
            values[key] = v
        return v

    # Cells that straddle the surface: one vertex each at the mean of its edge crossings.
    corners = [(a, b, c) for a in (0, 1) for b in (0, 1) for c in (0, 1)]
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if sum(abs(corners[a][t] - corners[b][t]) for t in range(3)) == 1]
    cell_vertex = {}
    verts = []
    candidates = set()
    for (ci, cj, ck), c in cval.items():
        if abs(c) <= near:
            for a in range(coarse):
                for b in range(coarse):
                    for d in range(coarse):
                        candidates.add((ci * coarse + a, cj * coarse + b, ck * coarse + d))
    for (i, j, k) in sorted(candidates):
        if i >= n[0] - 1 or j >= n[1] - 1 or k >= n[2] - 1:
            continue
        vals = [val(i + a, j + b, k + c) for a, b, c in corners]
        if all(v > 0 for v in vals) or all(v <= 0 for v in vals):
            continue
        acc, cnt = [0.0, 0.0, 0.0], 0
        for a, b in edges:
            va, vb = vals[a], vals[b]
            if (va > 0) != (vb > 0):
                t = va / (va - vb)
                for ax in range(3):
                    acc[ax] += corners[a][ax] + t * (corners[b][ax] - corners[a][ax])
                cnt += 1
        p = tuple(origin[ax] + ([i, j, k][ax] + acc[ax] / cnt) * step for ax in range(3))
        cell_vertex[(i, j, k)] = len(verts)
        verts.append(p)
    # Quads across every grid edge with a sign change, joining the four cells around it.
    quads = []
    for (i, j, k) in cell_vertex:
        for ax in range(3):
            # The edge from grid point (i+1,j+1,k+1)-offset along ax: use the edge at the cell's max corner.
            o = [i + 1, j + 1, k + 1]
            a0 = list(o)
            a0[ax] -= 1
            va, vb = val(*a0), val(*o)
            if (va > 0) == (vb > 0):
                continue
            u, w = [(1, 2), (0, 2), (0, 1)][ax]
            cells = []
            for du, dw in ((0, 0), (1, 0), (1, 1), (0, 1)):
                c = [i, j, k]
                c[ax] = o[ax] - 1
                c[u] = o[u] - du
                c[w] = o[w] - dw
                cells.append(tuple(c))
            if all(c in cell_vertex for c in cells):
                quads.append(tuple(cell_vertex[c] for c in cells))
    return verts, quads


def relax_to_surface(f, p, iterations=2, h=1e-4):
    """Moves p onto the zero level set along the numerical gradient."""
    for _ in range(iterations):
        d = f(p)
        g = ((f((p[0] + h, p[1], p[2])) - f((p[0] - h, p[1], p[2]))) / (2 * h),
             (f((p[0], p[1] + h, p[2])) - f((p[0], p[1] - h, p[2]))) / (2 * h),
             (f((p[0], p[1], p[2] + h)) - f((p[0], p[1], p[2] - h))) / (2 * h))
        gg = v_dot(g, g)
        if gg < 1e-12:
            break
        p = v_sub(p, v_mul(g, d / gg))
    return p


def gradient(f, p, h=2e-4):
    return ((f((p[0] + h, p[1], p[2])) - f((p[0] - h, p[1], p[2]))),
            (f((p[0], p[1] + h, p[2])) - f((p[0], p[1] - h, p[2]))),
            (f((p[0], p[1], p[2] + h)) - f((p[0], p[1], p[2] - h))))


def oriented_triangles(verts, quads, f):
    """Each quad as two triangles, wound counter-clockwise seen from outside (normal along grad f)."""
    tris = []
    for q in quads:
        for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3])):
            a, b, c = (verts[i] for i in t)
            nrm = v_cross(v_sub(b, a), v_sub(c, a))
            if v_len(nrm) < 1e-14:
                continue
            centre = v_mul(v_add(v_add(a, b), c), 1.0 / 3.0)
            if v_dot(nrm, gradient(f, centre)) < 0:
                t = (t[0], t[2], t[1])
            tris.append(t)
    return tris


def bind_weights(shape, p):
    d = shape.bone_distances(p)
    dmin = min(d.values())
    w = {b: math.exp(-(v - dmin) / BLEND_SIGMA) for b, v in d.items()}
    w = {b: v for b, v in w.items() if v >= WEIGHT_MIN}
    s = sum(w.values())
    return {b: v / s for b, v in w.items()}


def build_hand_mesh():
    """The hand's skin and its nails: dict with verts, texcoords, faces, weights (per vertex bone -> w)."""
    shape = HandShape()
    verts, quads = surface_net(shape.sdf, GRID_STEP, BOUNDS)
    verts = [relax_to_surface(shape.sdf, p) for p in verts]
    tris = oriented_triangles(verts, quads, shape.sdf)
    weights = [bind_weights(shape, p) for p in verts]
    xmin, xmax = BOUNDS[0]
    tex = []
    for p, w in zip(verts, weights):
        t = sum(v * shape.along(b, p) for b, v in w.items())
        tex.append(((p[0] - xmin) / (xmax - xmin), t))
    # Nails: the dorsal (-y) end of every distal phalanx, as a rounded rectangle.
    nail_vertex = []
    for p, w in zip(verts, weights):
        bone = max(w, key=w.get)
        inside = False
        if bone.endswith("_3") or bone == "operator_thumb_2":
            pos, rot, length = shape.frames[bone]
            local = m_tvec(rot, v_sub(p, pos))
            radius = [r for nm, _x, _a, _l, r in FINGERS if bone == f"operator_{nm}_3"]
            radius = radius[0] if radius else THUMB[2][1]
            u = local[2] / length
            inside = (local[1] < -0.25 * radius and (local[0] / (0.70 * radius)) ** 4 + ((u - 0.72) / 0.40) ** 4 < 1.0)
        nail_vertex.append(inside)
    return {"shape": shape, "verts": verts, "tex": tex, "faces": tris, "weights": weights, "nail": nail_vertex}


def sub_mesh(mesh, keep_face):
    """The faces for which keep_face(face) holds, with their vertices renumbered."""
    index, verts, tex, weights, faces = {}, [], [], [], []
    for f in mesh["faces"]:
        if not keep_face(f):
            continue
        g = []
        for i in f:
            if i not in index:
                index[i] = len(verts)
                verts.append(mesh["verts"][i])
                tex.append(mesh["tex"][i])
                weights.append(mesh["weights"][i])
            g.append(index[i])
        faces.append(tuple(g))
    return {"verts": verts, "tex": tex, "faces": faces, "weights": weights}


SLEEVE_CUFF_Z = -0.125     # m below the palm centre: the skin ends here (about 7 cm below the wrist crease)
SLEEVE_END_Z = -0.62


def build_sleeve():
    """A loose sleeve over the forearm: an elliptical tube with soft folds, its cuff closed against
    the forearm, bound to the hand body only."""
    rings, around = 44, 40
    verts, tex = [], []
    for i in range(rings + 1):
        z = SLEEVE_CUFF_Z + (SLEEVE_END_Z - SLEEVE_CUFF_Z) * i / rings
        t = (SLEEVE_CUFF_Z - z) / (SLEEVE_CUFF_Z - SLEEVE_END_Z)
        ax, ay = 0.0355 + 0.010 * t, 0.0290 + 0.008 * t
        for j in range(around):
            a = 2 * math.pi * j / around
            fold = 1.0 + 0.035 * math.sin(3 * a + 31 * z) + 0.02 * math.sin(7 * a - 53 * z) * (0.5 + 0.5 * t)
            verts.append((ax * fold * math.cos(a), ay * fold * math.sin(a) - 0.001, z))
            tex.append((j / around, 4 * t))
    # The cuff: an inner ring on the forearm closes the opening.
    inner = len(verts)
    for j in range(around):
        a = 2 * math.pi * j / around
        verts.append((0.0285 * math.cos(a), 0.0215 * math.sin(a) - 0.001, SLEEVE_CUFF_Z + 0.002))
        tex.append((j / around, 0.0))
    end = len(verts)
    verts.append((0.0, -0.001, SLEEVE_END_Z))
    tex.append((0.5, 4.0))
    faces = []
    for i in range(rings):
        for j in range(around):
            a, b = i * around + j, i * around + (j + 1) % around
            c, d = a + around, b + around
            faces += [(a, c, b), (b, c, d)]
    for j in range(around):
        a, b = j, (j + 1) % around
        faces += [(inner + j, a, inner + (j + 1) % around), (inner + (j + 1) % around, a, b)]
        last = rings * around
        faces.append((last + j, end, last + (j + 1) % around))
    return {"verts": verts, "tex": tex, "faces": faces, "weights": [{"operator_hand": 1.0}] * len(verts)}


def skin_xml(name, material, mesh, frames, inflate=0.0, indent="    "):
    """An <asset> <skin> element: vertices, texcoords, faces and per-bone vertex ids and weights."""
    fmt = lambda x: f"{x:.5g}"
    vert = " ".join(fmt(c) for p in mesh["verts"] for c in p)
    texc = " ".join(fmt(c) for t in mesh["tex"] for c in t)
    face = " ".join(str(i) for f in mesh["faces"] for i in f)
    bones = {}
    for i, w in enumerate(mesh["weights"]):
        for b, v in w.items():
            bones.setdefault(b, []).append((i, v))
    order = ["operator_hand"] + [b for b in frames if b != "operator_hand"]
    out = [f'{indent}<skin name="{name}" material="{material}" inflate="{inflate:g}" vertex="{vert}" texcoord="{texc}" face="{face}">']
    for b in order:
        if b not in bones:
            continue
        pos, rot, _ = frames[b]
        q = m_quat(rot)
        ids = " ".join(str(i) for i, _ in bones[b])
        ws = " ".join(f"{v:.4g}" for _, v in bones[b])
        out.append(f'{indent}  <bone body="{b}" bindpos="{" ".join(fmt(c) for c in pos)}" '
                   f'bindquat="{" ".join(f"{c:.9g}" for c in q)}" vertid="{ids}" vertweight="{ws}"/>')
    out.append(f"{indent}</skin>")
    return "\n".join(out)


# ---------------------------------------------------------------------------------------------------
# Textures (PNG, written without third-party modules): the skin's detail texture, grey-scale-like around
# 0.9 with a faint red bias in the creases, which MuJoCo multiplies by the material's rgba (so
# sim::OperatorHand still sets the skin tone), and the sleeve's fabric. Deterministic: a fixed hash.

SKIN_TEXTURE = (256, 512)       # s (across the hand) x t (wrist 0, knuckles 0.5, fingertips 1)
SKIN_TEXTURE_MEAN = 0.90        # mean texel; sim::OperatorHand divides the skin colour by it
FABRIC_TEXTURE = (128, 128)


def write_png(path, width, height, rows):
    """rows: list of bytes objects, 3 * width each (RGB 8 bit)."""
    raw = b"".join(b"\x00" + r for r in rows)

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)


def hash01(i, j, seed):
    h = (i * 374761393 + j * 668265263 + seed * 2147483647) & 0xFFFFFFFF
    h = ((h ^ (h >> 13)) * 1274126177) & 0xFFFFFFFF
    return ((h ^ (h >> 16)) & 0xFFFFFF) / float(0xFFFFFF)


def value_noise(x, y, seed, period_x):
    """Smooth value noise in [0, 1], periodic in x with `period_x` cells."""
    i, j = int(math.floor(x)), int(math.floor(y))
    fx, fy = x - i, y - j
    fx, fy = fx * fx * (3 - 2 * fx), fy * fy * (3 - 2 * fy)
    a = hash01(i % period_x, j, seed)
    b = hash01((i + 1) % period_x, j, seed)
    c = hash01(i % period_x, j + 1, seed)
    d = hash01((i + 1) % period_x, j + 1, seed)
    return a + (b - a) * fx + (c - a) * fy + (a - b - c + d) * fx * fy


def crease(t_px, centre_px, width_px):
    d = (t_px - centre_px) / width_px
    return math.exp(-d * d)


def skin_texture():
    w, h = SKIN_TEXTURE
    rows_t = {  # texture rows (t) of the creases: (t, depth, count)
        "wrist": (0.285, 0.05, 2),
        "mcp": (0.5 + 0.5 * T_FINGER_JOINTS[0] + 0.012, 0.07, 2),
        "pip": (0.5 + 0.5 * T_FINGER_JOINTS[1], 0.16, 3),
        "dip": (0.5 + 0.5 * T_FINGER_JOINTS[2], 0.13, 2),
    }
    rows = []
    for v in range(h):
        t = 1.0 - (v + 0.5) / h     # OpenGL texture t = 0 at the image's last row
        row = bytearray()
        for u in range(w):
            s = (u + 0.5) / w
            # Mottling: three octaves of smooth noise, and fine pores.
            m = (0.55 * (value_noise(s * 12, t * 24, 1, 12) - 0.5) + 0.30 * (value_noise(s * 28, t * 56, 2, 28) - 0.5)
                 + 0.15 * (value_noise(s * 64, t * 128, 3, 64) - 0.5))
            pores = hash01(u, v, 7) - 0.5
            k = 1.0 + 0.10 * m + 0.025 * pores
            red = 1.0 + 0.03 * (value_noise(s * 8, t * 16, 4, 8) - 0.5)   # blotches of redder skin
            # Creases at the joints (finger band) and the wrist, wavy across the hand.
            c = 0.0
            for _name, (tc, depth, count) in rows_t.items():
                for n in range(count):
                    centre = (tc + (n - (count - 1) / 2) * 0.006) * h
                    wave = 1.5 * math.sin(s * 23 + 7 * n + tc * 40) + 0.6 * math.sin(s * 61 + n)
                    broken = 0.35 + 0.65 * value_noise(s * 30, n + 10 * tc, 5, 30)
                    c = max(c, depth * broken * crease(t * h + wave, centre, 0.9 + 0.3 * n))
            # Faint palm lines in the palm band.
            if 0.33 < t < 0.49:
                for tc, slope, phase in ((0.455, 0.06, 0.0), (0.425, -0.08, 1.3), (0.39, 0.12, 2.1)):
                    centre = (tc + slope * (s - 0.4) + 0.004 * math.sin(s * 20 + phase)) * h
                    c = max(c, 0.08 * crease(t * h, centre, 1.1))
            base = SKIN_TEXTURE_MEAN * k
            r, g, b = base * red * (1 - 0.80 * c), base * (1 - 1.1 * c), base * (1 - 1.0 * c)
            row += bytes(max(0, min(255, int(round(255 * x)))) for x in (r, g, b))
        rows.append(bytes(row))
    return w, h, rows


def fabric_texture():
    w, h = FABRIC_TEXTURE
    rows = []
    for v in range(h):
        row = bytearray()
        for u in range(w):
            weave = 0.5 + 0.5 * math.sin(2 * math.pi * u / 4) * math.sin(2 * math.pi * v / 4)
            m = value_noise(u / 16, v / 16, 11, w // 16) - 0.5
            k = 0.86 + 0.06 * weave + 0.08 * m + 0.04 * (hash01(u, v, 12) - 0.5)
            row += bytes([max(0, min(255, int(round(255 * k))))] * 3)
        rows.append(bytes(row))
    return w, h, rows


WALL_TEXTURE = (256, 192)


def wall_texture():
    """A painted wall, tinted by the backdrop's material colour: even, with a soft lateral fall-off of the
    light (15 % across; the real plain wall of hands_plain_wall/ is 25 % darker on one side), faint
    low-frequency patchiness (+-2 %) and a fine roller stipple (+-1.5 %)."""
    w, h = WALL_TEXTURE
    rows = []
    for v in range(h):
        row = bytearray()
        for u in range(w):
            x, y = u / (w - 1), v / (h - 1)
            k = 0.93 - 0.15 * (x - 0.5) - 0.04 * (y - 0.5) ** 2
            k += 0.04 * (value_noise(u / 48, v / 48, 21, 1000) - 0.5)
            k += 0.03 * (hash01(u, v, 22) - 0.5)
            row += bytes([max(0, min(255, int(round(255 * k))))] * 3)
        rows.append(bytes(row))
    return w, h, rows


def hand_mjcf(mesh, nails, sleeve):
    frames = mesh["shape"].frames
    body = [
        '    <body name="operator_hand" mocap="true" pos="0 0.4 1.2" quat="0.707106781 0.707106781 0 0">',
        f'      <geom name="operator_palm" type="box" size="{PALM_HALF[0]} {PALM_HALF[1]} {PALM_HALF[2]}" '
        f'material="operator_skin" contype="0" conaffinity="0" group="{HIDDEN_GROUP}" density="{DENSITY}"/>',
        f'      <geom name="operator_forearm" type="capsule" fromto="0 0 -0.035 0 0 {-0.035 - FOREARM_LENGTH:.6g}" '
        f'size="{FOREARM_RADIUS}" material="operator_skin" contype="0" conaffinity="0" group="{HIDDEN_GROUP}" density="{DENSITY}"/>',
    ]
    for f in FINGERS:
        body += finger(*f, indent="      ")
    body += thumb("      ")
    body.append('    </body>')
    return "\n".join([
        '<!-- Generated by models/tools/generate_operator_hand.py; edit the generator, not this file.',
        '     The operator\'s hand for finger counting (parallel-manipulator paper sec. 4): a mocap body',
        '     "operator_hand" with forearm, palm and five fingers of capsules on spring-held hinges (mass and',
        f'     inertia; geom group {HIDDEN_GROUP}, not drawn), seen through three skins bound to those bodies: the',
        '     hand ("operator_skin": rounded palm, knuckles, tapered phalanges, thumb, wrist and forearm; a',
        '     detail texture multiplied by the material colour), its nails ("operator_nails") and a sleeve',
        '     ("operator_sleeve"). Touches nothing. Include it in any scene: <include file="operator_hand.xml"/>',
        '     (from a model in models/: the textures are textures/operator_*.png); drive it with sim::OperatorHand. -->',
        '<mujoco model="operator_hand">',
        '  <asset>',
        '    <texture name="operator_skin" type="2d" file="textures/operator_skin.png"/>',
        '    <texture name="operator_fabric" type="2d" file="textures/operator_fabric.png"/>',
        '    <material name="operator_skin" texture="operator_skin" rgba="0.78 0.57 0.44 1" specular="0.18" shininess="0.35" reflectance="0"/>',
        '    <material name="operator_nail" rgba="0.86 0.70 0.64 1" specular="0.45" shininess="0.7" reflectance="0"/>',
        '    <material name="operator_sleeve" texture="operator_fabric" rgba="0.16 0.20 0.30 1" specular="0.02" shininess="0.05" reflectance="0"/>',
        skin_xml("operator_skin", "operator_skin", mesh, frames),
        skin_xml("operator_nails", "operator_nail", nails, frames, inflate=0.0003),
        skin_xml("operator_sleeve", "operator_sleeve", sleeve, frames),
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


# The key light: three spot lights spread over a KEY_SPREAD-wide square about one point, with a specular
# part for the skin's sheen. The first (KEY_SHARES[0] of the intensity) casts a shadow (a 1024 px shadow
# map, SHADOW_SIZE, whose filtered edge is about 1 px at the hand), the other two light the shadow from
# beside it, so that the shadow is partial and its edge soft, as under a real room light. Three
# shadow-casting spots would give a true penumbra but cost 3-4 times the frame time of one with OSMesa
# (BM_GestureFrame at load 10: one 52 ms, two 118 ms, three 170 ms, none 47 ms; docs/gesture.md).
KEY_POS = (0.5, -0.3, 2.2)
KEY_DIR = (-0.3, 0.6, -0.6)
KEY_DIFFUSE = 0.35
KEY_SPECULAR = 0.15
KEY_SHARES = (0.6, 0.2, 0.2)
KEY_SPREAD = 0.25   # m
SHADOW_SIZE = 1024


def key_lights():
    out = []
    offsets = [(-0.1, 0.0), (0.5, -0.4), (-0.5, 0.5)]
    for i, ((ox, oz), share) in enumerate(zip(offsets, KEY_SHARES)):
        pos = (KEY_POS[0] + ox * KEY_SPREAD, KEY_POS[1], KEY_POS[2] + oz * KEY_SPREAD)
        d, sp = KEY_DIFFUSE * share, KEY_SPECULAR * share
        out.append(f'      <light name="gesture_key_{i}" pos="{pos[0]:.4g} {pos[1]:.4g} {pos[2]:.4g}" dir="{KEY_DIR[0]} {KEY_DIR[1]} {KEY_DIR[2]}" '
                   f'diffuse="{d:.4g} {d:.4g} {d:.4g}" specular="{sp:.4g} {sp:.4g} {sp:.4g}" cutoff="50" '
                   f'castshadow="{"true" if i == 0 else "false"}"/>')
    return out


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
        '     (material "gesture_backdrop": a grey checker tinted by its rgba, texture switchable, e.g. to the painted wall "gesture_wall"), skin-coloured',
        '     distractor discs on it ("gesture_distractor_<i>", i < ' + str(DISTRACTORS) + '), a key light of three spots (one casts a shadow, the others soften it) and a fill light. The skin test needs a',
        '     background that is not skin-coloured (a wooden table is), hence a booth of its own. -->',
        '<mujoco model="gesture_booth">',
        '  <asset>',
        '    <texture name="gesture_backdrop" type="2d" builtin="checker" rgb1="1 1 1" rgb2="0.8 0.8 0.8" width="256" height="256"/>',
        '    <texture name="gesture_wall" type="2d" file="textures/gesture_wall.png"/>',
        '    <material name="gesture_backdrop" texture="gesture_backdrop" texrepeat="8 6" rgba="0.25 0.35 0.6 1" specular="0"/>',
        *mats,
        '  </asset>',
        '  <worldbody>',
        f'    <body name="gesture_booth" pos="{BOOTH_POS[0]} {BOOTH_POS[1]} {BOOTH_POS[2]}">',
        *key_lights(),
        '      <light name="gesture_fill" pos="-0.6 0.2 1.6" dir="0.4 0.5 -0.2" diffuse="0.15 0.15 0.15" specular="0.03 0.03 0.03" castshadow="false"/>',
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
        f'  <visual><global offwidth="640" offheight="480"/><quality shadowsize="{SHADOW_SIZE}"/>',
        '    <headlight ambient="0.3 0.3 0.3" diffuse="0.25 0.25 0.25" specular="0 0 0"/></visual>',
        '</mujoco>',
        '',
    ])


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    models = os.path.dirname(here)
    mesh = build_hand_mesh()
    nails = sub_mesh(mesh, lambda f: all(mesh["nail"][i] for i in f))
    sleeve = build_sleeve()
    for name, text in (("operator_hand.xml", hand_mjcf(mesh, nails, sleeve)), ("gesture_booth.xml", booth_mjcf()),
                       ("gesture_stage.xml", stage_mjcf())):
        with open(os.path.join(models, name), "w") as f:
            f.write(text)
    textures = os.path.join(models, "textures")
    os.makedirs(textures, exist_ok=True)
    write_png(os.path.join(textures, "operator_skin.png"), *skin_texture())
    write_png(os.path.join(textures, "operator_fabric.png"), *fabric_texture())
    write_png(os.path.join(textures, "gesture_wall.png"), *wall_texture())
    print(f"operator_hand.xml: skin {len(mesh['verts'])} vertices, {len(mesh['faces'])} faces; "
          f"nails {len(nails['verts'])} vertices; sleeve {len(sleeve['verts'])} vertices")


if __name__ == "__main__":
    main()
