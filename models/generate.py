#!/usr/bin/python3
"""Generates the example subject models, marker sets and camera rigs in models/.

Run from anywhere with the Python standard library only:

    /usr/bin/python3 models/generate.py            # (re)write every file
    /usr/bin/python3 models/generate.py --check    # verify the files are current

Writes (formats/SPEC.md: mc.model, mc.markerset, mc.calibration):
  human20.yaml human34.yaml human41.yaml human115.yaml      subject models
  human<N>.markers40.yaml human<N>.markers20.yaml           marker sets per model
  cmu_bvh.markers40.yaml cmu_bvh.markers20.yaml             for the CMU BVH skeleton
  studio10.yaml studio16.yaml                               camera rigs

The cmu_bvh marker sets are placed from the HIERARCHY of the CMU BVH file
(../shared/data/motion/cmu_131_01.bvh beside the checkout, or --bvh PATH),
read at generation time and never copied. Without that file those two outputs
are left as they are (and --check skips them).

Every output is checked before it is written: DOF counts, markers on existing
links, markers outside every capsule and 0.5-4 cm off the nearest capsule
surface, no two markers of a set closer than 4 cm in the default pose,
orthonormal camera rotations, the whole capture volume inside every image.
Output is deterministic: the same script writes byte-identical files.
"""

import argparse
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_BVH = os.path.join(HERE, "..", "..", "shared", "data", "motion", "cmu_131_01.bvh")
BVH_METERS_PER_UNIT = 0.056


# ----------------------------------------------------------------------------
# Small vector helpers (tuples of floats).

def add(a, b):
    return tuple(x + y for x, y in zip(a, b))


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def scale(a, s):
    return tuple(x * s for x in a)


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a):
    return math.sqrt(dot(a, a))


def normalize(a):
    n = norm(a)
    return tuple(x / n for x in a)


def point_segment_distance(p, a, b):
    ab = sub(b, a)
    denom = dot(ab, ab)
    t = 0.0 if denom == 0 else max(0.0, min(1.0, dot(sub(p, a), ab) / denom))
    return norm(sub(p, add(a, scale(ab, t))))


def num(v, digits=4):
    """A short decimal for YAML: rounded, no trailing zeros, no '-0'."""
    text = ("%." + str(digits) + "f") % v
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def vec(values, digits=4):
    return "[" + ", ".join(num(v, digits) for v in values) + "]"


# ----------------------------------------------------------------------------
# The human skeleton in its default pose: standing, arms hanging at the sides
# with the palms facing the thighs (thumbs forward), feet parallel pointing
# forward. World and every link frame: x forward, y to the subject's left, z
# up; in the default pose every link frame is parallel to the world, so a
# joint's offset is the difference of two joint centres and marker offsets are
# world positions minus the link origin. Proportions after Drillis & Contini /
# Winter for a 1.75 m adult (thigh 0.42, shank 0.40, upper arm 0.31, forearm
# 0.25, hand 0.18 m; hip centres 0.18 m apart, shoulder centres 0.37 m).
#
# Left-side geometry is given; the right side is its mirror image (y -> -y).
# Joint axes are mirrored as axial vectors, (x, y, z) -> (-x, y, -z), so a
# positive hinge or universal angle means the same anatomical motion on both
# sides. Ball joints hold rotation vectors, which are not mirrored: their
# limits are (rx and rz change sign and swap bounds on the right).

JOINT_CENTRES = {  # world, default pose, metres (left side for paired links)
    "pelvis": (0.0, 0.0, 0.95),     # root: between the hip centres, 5 cm above
    "spine": (-0.03, 0.0, 1.05),    # L5/S1
    "spine1": (-0.035, 0.0, 1.13),  # L2/L3 (human115)
    "spine2": (-0.04, 0.0, 1.21),   # T12/L1 (human115)
    "chest": (-0.04, 0.0, 1.30),    # T8/T9: the upper thorax rotates on the lower
    "neck": (-0.05, 0.0, 1.49),     # C7/T1
    "neck1": (-0.04, 0.0, 1.545),   # C3/C4 (human115)
    "head": (-0.025, 0.0, 1.595),   # C1/occiput
    "clavicle": (0.04, 0.02, 1.44),     # sternoclavicular joint
    "scapula": (-0.02, 0.165, 1.455),   # acromioclavicular joint (human115)
    "shoulder": (-0.03, 0.185, 1.42),   # glenohumeral centre
    "elbow": (-0.03, 0.185, 1.11),
    "forearm": (-0.03, 0.185, 0.99),    # radio-ulnar twist, 40 % down the forearm (human115)
    "wrist": (-0.03, 0.185, 0.86),
    "hip": (0.0, 0.09, 0.90),
    "knee": (0.0, 0.09, 0.48),
    "ankle": (0.0, 0.09, 0.08),
    "toes": (0.14, 0.09, 0.02),         # metatarsophalangeal joint
}

# Capsules (world, default pose; start, end, radius in metres), left side.
CAPSULES = {
    "pelvis": ((-0.03, -0.07, 0.93), (-0.03, 0.07, 0.93), 0.10),
    "spine": ((0.02, 0.0, 1.10), (0.02, 0.0, 1.22), 0.12),     # abdomen, lower ribs
    "chest": ((0.03, 0.0, 1.30), (-0.02, 0.0, 1.38), 0.11),    # upper thorax
    "neck": ((-0.035, 0.0, 1.50), (-0.02, 0.0, 1.57), 0.055),
    "head": ((-0.005, 0.0, 1.645), (-0.005, 0.0, 1.665), 0.09),
    "clavicle": ((0.04, 0.04, 1.44), (-0.01, 0.14, 1.45), 0.03),
    "shoulder": ((-0.03, 0.185, 1.39), (-0.03, 0.185, 1.14), 0.048),   # upper arm
    "elbow": ((-0.03, 0.185, 1.09), (-0.03, 0.185, 0.88), 0.036),      # forearm
    "wrist": ((-0.03, 0.185, 0.835), (-0.03, 0.185, 0.71), 0.028),     # hand with fingers
    "hip": ((0.0, 0.09, 0.84), (0.0, 0.09, 0.54), 0.07),               # thigh
    "knee": ((0.0, 0.09, 0.44), (0.0, 0.09, 0.11), 0.05),              # shank
    "ankle": ((-0.04, 0.09, 0.04), (0.12, 0.09, 0.035), 0.035),        # foot
    "toes": ((0.15, 0.09, 0.025), (0.17, 0.09, 0.025), 0.018),
}
# human115 splits some segments; these replace or add to the above there.
CAPSULES_115 = {
    "spine": ((0.02, 0.0, 1.08), (0.02, 0.0, 1.11), 0.12),
    "spine1": ((0.02, 0.0, 1.14), (0.02, 0.0, 1.17), 0.12),
    "spine2": ((0.02, 0.0, 1.20), (0.02, 0.0, 1.22), 0.12),
    "neck": ((-0.035, 0.0, 1.50), (-0.03, 0.0, 1.53), 0.055),
    "neck1": ((-0.03, 0.0, 1.55), (-0.02, 0.0, 1.57), 0.05),
    "clavicle": ((0.04, 0.04, 1.44), (-0.01, 0.14, 1.45), 0.03),
    "scapula": ((-0.02, 0.165, 1.45), (-0.03, 0.185, 1.42), 0.025),
    "elbow": ((-0.03, 0.185, 1.09), (-0.03, 0.185, 0.99), 0.037),
    "forearm": ((-0.03, 0.185, 0.97), (-0.03, 0.185, 0.88), 0.033),
    "wrist": ((-0.03, 0.185, 0.835), (-0.03, 0.185, 0.785), 0.03),     # palm only
}

# Fingers of the left hand (human115), relative to the wrist joint centre:
# fingers point down (-z), the palm faces the thigh (-y), the thumb is in
# front (+x). (name, parent, offset from the parent joint, segment vector to
# the next joint or the tip, capsule radius, joint, axis, axis2, limits).
# Flexion of the fingers curls them toward the palm: about -x on the left.
FINGER_FLEX = (-1.0, 0.0, 0.0)
SPREAD = (0.0, 1.0, 0.0)
THUMB_FLEX = (0.0, 1.0, 0.0)            # thumb flexion sweeps it across the palm
THUMB_ABD = (-0.866025, 0.0, -0.5)      # palmar abduction: away from the palm plane
THUMB_DIR = (0.5, 0.0, -0.866025)       # the thumb points forward and down
FINGERS = [
    # thumb: CMC (saddle, 2), MCP (2), IP (1)
    ("thumb1", "wrist", (0.02, -0.01, -0.025), scale(THUMB_DIR, 0.045), 0.012,
     "universal", THUMB_FLEX, THUMB_ABD, [(-15, 45), (-10, 60)]),
    ("thumb2", "thumb1", scale(THUMB_DIR, 0.045), scale(THUMB_DIR, 0.032), 0.011,
     "universal", THUMB_FLEX, THUMB_ABD, [(-10, 60), (-10, 15)]),
    ("thumb3", "thumb2", scale(THUMB_DIR, 0.032), scale(THUMB_DIR, 0.025), 0.01,
     "hinge", THUMB_FLEX, None, [(-15, 80)]),
    # index and middle: MCP (2), PIP (1), DIP (1)
    ("index1", "wrist", (0.03, 0.0, -0.095), (0.0, 0.0, -0.045), 0.01,
     "universal", FINGER_FLEX, SPREAD, [(-20, 90), (-20, 20)]),
    ("index2", "index1", (0.0, 0.0, -0.045), (0.0, 0.0, -0.025), 0.009,
     "hinge", FINGER_FLEX, None, [(-5, 110)]),
    ("index3", "index2", (0.0, 0.0, -0.025), (0.0, 0.0, -0.02), 0.008,
     "hinge", FINGER_FLEX, None, [(-5, 80)]),
    ("middle1", "wrist", (0.01, 0.0, -0.1), (0.0, 0.0, -0.05), 0.01,
     "universal", FINGER_FLEX, SPREAD, [(-20, 90), (-20, 20)]),
    ("middle2", "middle1", (0.0, 0.0, -0.05), (0.0, 0.0, -0.03), 0.009,
     "hinge", FINGER_FLEX, None, [(-5, 110)]),
    ("middle3", "middle2", (0.0, 0.0, -0.03), (0.0, 0.0, -0.022), 0.008,
     "hinge", FINGER_FLEX, None, [(-5, 80)]),
    # ring and little: CMC (1, the palm's arch), MCP (2), PIP (1), DIP (1)
    ("ring0", "wrist", (-0.01, 0.0, -0.02), (0.0, 0.0, -0.075), 0.012,
     "hinge", FINGER_FLEX, None, [(0, 20)]),
    ("ring1", "ring0", (0.0, 0.0, -0.075), (0.0, 0.0, -0.047), 0.0095,
     "universal", FINGER_FLEX, SPREAD, [(-20, 90), (-20, 20)]),
    ("ring2", "ring1", (0.0, 0.0, -0.047), (0.0, 0.0, -0.028), 0.0085,
     "hinge", FINGER_FLEX, None, [(-5, 110)]),
    ("ring3", "ring2", (0.0, 0.0, -0.028), (0.0, 0.0, -0.021), 0.0075,
     "hinge", FINGER_FLEX, None, [(-5, 80)]),
    ("little0", "wrist", (-0.025, 0.0, -0.02), (-0.003, 0.0, -0.065), 0.011,
     "hinge", FINGER_FLEX, None, [(0, 25)]),
    ("little1", "little0", (-0.003, 0.0, -0.065), (0.0, 0.0, -0.037), 0.0085,
     "universal", FINGER_FLEX, SPREAD, [(-20, 90), (-25, 25)]),
    ("little2", "little1", (0.0, 0.0, -0.037), (0.0, 0.0, -0.02), 0.0075,
     "hinge", FINGER_FLEX, None, [(-5, 110)]),
    ("little3", "little2", (0.0, 0.0, -0.02), (0.0, 0.0, -0.019), 0.007,
     "hinge", FINGER_FLEX, None, [(-5, 80)]),
]

# Ball-joint limits (left side), per rotation-vector component [rx, ry, rz] in
# degrees, about the parent's world-parallel axes at the joint; the signs are
# spelled out in the YAML header that model_header() writes.
BALL_LIMITS = {
    # lumbar + lower thorax as one segment (human34/41): rx lateral bend
    # (positive: toward the right), ry flexion (positive: forward), rz twist
    # (positive: toward the left).
    "spine": [(-30, 30), (-30, 60), (-40, 40)],
    "chest": [(-20, 20), (-20, 30), (-30, 30)],
    "neck": [(-45, 45), (-70, 50), (-70, 70)],
    # left shoulder: rx abduction, ry extension (flexion is negative), rz
    # external rotation.
    "shoulder": [(-40, 170), (-170, 60), (-90, 90)],
    # left hip: rx abduction, ry extension (flexion is negative), rz external
    # rotation.
    "hip": [(-30, 50), (-120, 30), (-40, 50)],
}
BALL_LIMITS_115 = {
    "spine": [(-15, 15), (-15, 30), (-10, 10)],
    "spine1": [(-15, 15), (-15, 30), (-10, 10)],
    "spine2": [(-15, 15), (-10, 25), (-20, 20)],
    "chest": [(-10, 10), (-10, 20), (-20, 20)],
    "neck": [(-25, 25), (-40, 30), (-25, 25)],
    "neck1": [(-20, 20), (-30, 25), (-25, 25)],
    "head": [(-10, 10), (-25, 20), (-40, 40)],
    # left clavicle at the sternoclavicular joint: rx elevation, ry axial
    # rotation, rz retraction.
    "clavicle": [(-10, 40), (-20, 40), (-25, 25)],
    # left scapula at the acromioclavicular joint.
    "scapula": [(-20, 20), (-20, 20), (-20, 20)],
}


def ball_limits(limits, side):
    if side == "l":
        return limits
    (rx, ry, rz) = limits
    return [(-rx[1], -rx[0]), ry, (-rz[1], -rz[0])]


def mirror_point(p, side):
    return p if side == "l" else (p[0], -p[1], p[2])


def mirror_axis(a, side):
    return a if side == "l" else (-a[0], a[1], -a[2])


class LinkSpec:
    def __init__(self, name, parent, origin, joint, axis=None, axis2=None, limits=None,
                 default=None, capsule=None):
        self.name = name
        self.parent = parent
        self.origin = origin    # joint centre in the world, default pose
        self.joint = joint
        self.axis = axis
        self.axis2 = axis2
        self.limits = limits
        self.default = default
        self.capsule = capsule  # world (start, end, radius) or None


DOF_PER_JOINT = {"free": 6, "ball": 3, "universal": 2, "hinge": 1, "slider": 1, "fixed": 0}


# Per model: the joint of every shared segment, as (joint, axis, axis2, limits)
# for the left side (None: the link is absent from that model).
def segment_joints(dof):
    """{link: (joint, axis, axis2, limits)} for links other than the fingers."""
    fixed = ("fixed", None, None, None)
    ball = lambda name, table=BALL_LIMITS: ("ball", None, None, table[name])
    knee_hinge = ("hinge", (0.0, 1.0, 0.0), None, [(-5, 150)])
    elbow_hinge = ("hinge", (0.0, -1.0, 0.0), None, [(-5, 150)])
    wrist_universal = ("universal", (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0), [(-70, 80), (-35, 20)])
    ankle_hinge = ("hinge", (0.0, -1.0, 0.0), None, [(-50, 25)])
    j = {"pelvis": ("free", None, None, None)}
    if dof == 20:
        j.update(spine=fixed, chest=fixed, neck=fixed, head=fixed, clavicle=fixed,
                 shoulder=("universal", (0.0, -1.0, 0.0), (1.0, 0.0, 0.0), [(-60, 170), (-30, 170)]),
                 elbow=elbow_hinge, wrist=fixed, hip=ball("hip"), knee=knee_hinge,
                 ankle=fixed, toes=fixed)
    elif dof == 34:
        j.update(spine=ball("spine"), chest=fixed, neck=ball("neck"), head=fixed, clavicle=fixed,
                 shoulder=ball("shoulder"), elbow=elbow_hinge, wrist=wrist_universal,
                 hip=ball("hip"), knee=knee_hinge, ankle=ankle_hinge, toes=fixed)
    elif dof == 41:
        j.update(spine=ball("spine"), chest=ball("chest"), neck=ball("neck"), head=fixed,
                 clavicle=("universal", (1.0, 0.0, 0.0), (0.0, 0.0, -1.0), [(-10, 40), (-25, 25)]),
                 shoulder=ball("shoulder"), elbow=elbow_hinge, wrist=wrist_universal,
                 hip=ball("hip"), knee=knee_hinge, ankle=ankle_hinge, toes=fixed)
    elif dof == 115:
        b = lambda name: ("ball", None, None, BALL_LIMITS_115[name])
        j.update(spine=b("spine"), spine1=b("spine1"), spine2=b("spine2"), chest=b("chest"),
                 neck=b("neck"), neck1=b("neck1"), head=b("head"), clavicle=b("clavicle"),
                 scapula=b("scapula"), shoulder=ball("shoulder"), elbow=elbow_hinge,
                 forearm=("hinge", (0.0, 0.0, -1.0), None, [(-90, 80)]),
                 wrist=wrist_universal, hip=ball("hip"),
                 knee=("universal", (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), [(-5, 150), (-30, 30)]),
                 ankle=("universal", (0.0, -1.0, 0.0), (-1.0, 0.0, 0.0), [(-50, 25), (-20, 30)]),
                 toes=("hinge", (0.0, -1.0, 0.0), None, [(-40, 70)]))
    else:
        raise ValueError(dof)
    return j


def build_human(dof):
    """The link list of human<dof>, parents before children."""
    joints = segment_joints(dof)
    capsules = dict(CAPSULES)
    if dof == 115:
        capsules.update(CAPSULES_115)
    links = []

    def add_link(name, parent, segment, side=None):
        joint, axis, axis2, limits = joints[segment]
        origin = JOINT_CENTRES[segment]
        capsule = capsules.get(segment)
        if side is not None:
            origin = mirror_point(origin, side)
            axis = mirror_axis(axis, side) if axis else None
            axis2 = mirror_axis(axis2, side) if axis2 else None
            if joint == "ball":
                limits = ball_limits(limits, side)
            if capsule:
                capsule = (mirror_point(capsule[0], side), mirror_point(capsule[1], side), capsule[2])
        default = None
        if joint == "free":
            default = list(origin) + [0.0, 0.0, 0.0]
        links.append(LinkSpec(name, parent, origin, joint, axis, axis2, limits, default, capsule))

    add_link("pelvis", None, "pelvis")
    if dof == 115:
        add_link("spine", "pelvis", "spine")
        add_link("spine1", "spine", "spine1")
        add_link("spine2", "spine1", "spine2")
        add_link("chest", "spine2", "chest")
        add_link("neck", "chest", "neck")
        add_link("neck1", "neck", "neck1")
        add_link("head", "neck1", "head")
    else:
        add_link("spine", "pelvis", "spine")
        add_link("chest", "spine", "chest")
        add_link("neck", "chest", "neck")
        add_link("head", "neck", "head")
    for side in ("l", "r"):
        s = "_" + side
        add_link("clavicle" + s, "chest", "clavicle", side)
        if dof == 115:
            add_link("scapula" + s, "clavicle" + s, "scapula", side)
            add_link("shoulder" + s, "scapula" + s, "shoulder", side)
            add_link("elbow" + s, "shoulder" + s, "elbow", side)
            add_link("forearm" + s, "elbow" + s, "forearm", side)
            add_link("wrist" + s, "forearm" + s, "wrist", side)
            wrist = JOINT_CENTRES["wrist"]
            starts = {"wrist": wrist}
            for (name, parent, offset, segment, radius, joint, axis, axis2, limits) in FINGERS:
                origin = add(starts[parent], offset)
                starts[name] = origin
                end = add(origin, segment)
                capsule = (mirror_point(origin, side), mirror_point(end, side), radius)
                links.append(LinkSpec(
                    name + s, parent + s, mirror_point(origin, side), joint,
                    mirror_axis(axis, side), mirror_axis(axis2, side) if axis2 else None,
                    limits, None, capsule))
        else:
            add_link("shoulder" + s, "clavicle" + s, "shoulder", side)
            add_link("elbow" + s, "shoulder" + s, "elbow", side)
            add_link("wrist" + s, "elbow" + s, "wrist", side)
    for side in ("l", "r"):
        s = "_" + side
        add_link("hip" + s, "pelvis", "hip", side)
        add_link("knee" + s, "hip" + s, "knee", side)
        add_link("ankle" + s, "knee" + s, "ankle", side)
        add_link("toes" + s, "ankle" + s, "toes", side)
    total = sum(DOF_PER_JOINT[link.joint] for link in links)
    if total != dof:
        raise AssertionError("human%d has %d DOF" % (dof, total))
    return links


# ----------------------------------------------------------------------------
# Markers: the CMU 41-marker placement less RBAC (the asymmetric back marker,
# which only serves to tell left from right; our labeling has the model for
# that): 40 markers. World positions in the default pose (left side; R* are
# mirrored) and the segment each sits on.

MARKERS_LEFT = [
    # name, segment, world position (default pose)
    ("FHD", "head", (0.07, 0.065, 1.69)),        # front head, above the temple
    ("BHD", "head", (-0.095, 0.055, 1.665)),     # back head
    ("SHO", "shoulder_girdle", (-0.03, 0.185, 1.475)),  # acromion
    ("UPA", "shoulder", (-0.045, 0.245, 1.27)),  # upper arm, lateral, above mid
    ("ELB", "shoulder", (-0.035, 0.24, 1.11)),   # lateral humeral epicondyle
    ("FRM", "elbow", (-0.075, 0.205, 1.01)),     # forearm, dorsal, proximal third
    ("WRA", "forearm_distal", (0.015, 0.19, 0.865)),   # radial styloid (thumb side)
    ("WRB", "forearm_distal", (-0.075, 0.19, 0.865)),  # ulnar styloid (little-finger side)
    ("FIN", "wrist", (0.0, 0.212, 0.775)),       # back of the hand, 2nd metacarpal head
    ("FWT", "pelvis", (0.06, 0.12, 0.975)),      # front waist: anterior superior iliac spine
    ("BWT", "pelvis", (-0.125, 0.05, 0.99)),     # back waist: posterior superior iliac spine
    ("THI", "hip", (0.04, 0.16, 0.62)),          # lateral thigh, lower half
    ("KNE", "hip", (0.0, 0.152, 0.48)),          # lateral femoral epicondyle
    ("SHN", "knee", (0.05, 0.13, 0.25)),         # shin, anterolateral, lower half
    ("ANK", "knee", (-0.005, 0.145, 0.08)),      # lateral malleolus
    ("HEE", "ankle", (-0.09, 0.09, 0.045)),      # heel (calcaneus), at the back
    ("TOE", "ankle", (0.13, 0.08, 0.085)),       # dorsum over the 2nd metatarsal head
    ("MT5", "ankle", (0.10, 0.14, 0.03)),        # 5th metatarsal head, lateral
]
MARKERS_CENTRE = [
    ("C7", "chest", (-0.10, 0.0, 1.50)),         # spinous process of C7
    ("CLAV", "chest", (0.075, 0.0, 1.455)),      # jugular notch
    ("T10", "lower_thorax", (-0.115, 0.0, 1.26)),   # spinous process of T10
    ("STRN", "lower_thorax", (0.155, 0.0, 1.27)),   # xiphoid process
]
# The order of the 40-marker set (CMU's order less RBAC).
ORDER_40 = (["LFHD", "RFHD", "LBHD", "RBHD", "C7", "T10", "CLAV", "STRN"] +
            [p + m for p in ("L", "R") for m in ("SHO", "UPA", "ELB", "FRM", "WRA", "WRB", "FIN")] +
            ["LFWT", "RFWT", "LBWT", "RBWT"] +
            [p + m for p in ("L", "R") for m in ("THI", "KNE", "SHN", "ANK", "HEE", "TOE", "MT5")])
# The 20-marker subset: 3 on the pelvis, 2 on the head, the xiphoid (STRN), and
# per side the acromion, the elbow, the ulnar wrist, the hand, the knee, the
# ankle and the toe. Every DOF of the 20-, 34- and 41-DOF models is then
# observable (tests/models checks the rank of the stacked marker Jacobian);
# with 20 markers for 16 moving segments most links carry one marker, so
# poses hang on the joint chain. See models/README.md.
ORDER_20 = ["LFHD", "RBHD", "STRN",
            "LSHO", "LELB", "LWRB", "LFIN", "RSHO", "RELB", "RWRB", "RFIN",
            "LFWT", "RFWT", "LBWT",
            "LKNE", "LANK", "LTOE", "RKNE", "RANK", "RTOE"]


CENTRAL_LINKS = ("pelvis", "spine", "spine1", "spine2", "chest", "neck", "neck1", "head")


def marker_link(segment, side, dof):
    """The link a marker of `segment` is attached to in human<dof>."""
    s = "_" + side if side and segment not in CENTRAL_LINKS else ""
    if segment == "shoulder_girdle":
        return ("scapula" if dof == 115 else "clavicle") + s
    if segment == "forearm_distal":
        return ("forearm" if dof == 115 else "elbow") + s
    if segment == "lower_thorax":
        return "spine2" if dof == 115 else "spine"
    return segment + s


def human_markers(dof, links):
    """{name: (link, world position)} of the 40-marker set on human<dof>."""
    names = {link.name for link in links}
    markers = {}
    for prefix, side in (("L", "l"), ("R", "r")):
        for (name, segment, p) in MARKERS_LEFT:
            markers[prefix + name] = (marker_link(segment, side, dof), mirror_point(p, side))
    for (name, segment, p) in MARKERS_CENTRE:
        markers[name] = (marker_link(segment, None, dof), p)
    for name, (link, _) in markers.items():
        if link not in names:
            raise AssertionError("marker %s on unknown link %s of human%d" % (name, link, dof))
    return markers


# ----------------------------------------------------------------------------
# Checks.

def check_markers(title, markers, capsules, min_distance=0.04, surface_range=(0.005, 0.04)):
    """markers: {name: (link, world)}; capsules: {link: (a, b, r)} in the world."""
    problems = []
    names = sorted(markers)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            d = norm(sub(markers[a][1], markers[b][1]))
            if d < min_distance:
                problems.append("%s: %s and %s are %.3f m apart" % (title, a, b, d))
    if capsules:
        for name in names:
            p = markers[name][1]
            gaps = {link: point_segment_distance(p, c[0], c[1]) - c[2]
                    for link, c in capsules.items()}
            nearest = min(gaps.values())
            if nearest < surface_range[0] or nearest > surface_range[1]:
                problems.append("%s: marker %s is %.3f m off the nearest capsule surface" %
                                (title, name, nearest))
    return problems


# ----------------------------------------------------------------------------
# YAML writers.

def model_header(dof, links):
    counts = {}
    for link in links:
        counts[link.joint] = counts.get(link.joint, 0) + 1
    return f"""\
# human{dof}: a {dof}-DOF adult human subject model (about 1.75 m), for mocap tests.
# Generated by models/generate.py; edit that script and rerun it, not this file.
#
# Frames: world Z up. In the default pose (standing, arms at the sides, palms
# facing the thighs, thumbs forward) every link frame is parallel to the world:
# x forward, y to the subject's left, z up. Offsets and capsules in metres.
# The pelvis (root, free joint) sits between the hip centres, 0.95 m up.
#
# Sign conventions (positive angle =):
#   knee_*        flexion (hinge axis +y: the shank swings back)
#   elbow_*       flexion (axis -y: the forearm swings forward)
#   ankle_*       dorsiflexion (axis -y: the toes rise); second axis (human115): inversion
#   toes_*        extension (axis -y: the toes rise)
#   wrist_*       a1 flexion (toward the palm), a2 radial deviation (toward the thumb)
#   forearm_*     pronation (axis along the forearm)
#   shoulder_* (universal, human20) a1 flexion (arm forward), a2 abduction (arm out)
#   clavicle_* (universal, human41) a1 elevation, a2 protraction
#   finger links  a1/angle flexion (toward the palm), a2 spread
# Right-side axes mirror the left's, (x, y, z) -> (-x, y, -z), so these mean the
# same on both sides. Ball joints (hip, shoulder, spine, neck, ...) hold rotation
# vectors about the parent's (world-parallel) axes: ry > 0 bends a segment that
# points down backward (hip and shoulder extension; flexion is negative) and one
# that points up forward (spine and neck flexion); rx > 0 swings a left limb out
# (abduction) and a right limb in; rz > 0 turns a left limb outward (external
# rotation). Limits of ball joints are mirrored accordingly.
#
# Joints: {", ".join("%s %d" % (k, counts[k]) for k in ("free", "ball", "universal", "hinge", "fixed") if k in counts)}.
# markers: the 40-marker set (CMU 41-marker placement without RBAC), the same
# as human{dof}.markers40.yaml; human{dof}.markers20.yaml is the 20-marker subset.
"""


def model_yaml(dof, links, markers):
    out = [model_header(dof, links)]
    out.append("format: mc.model\nformat_version: 1\nname: human%d\nangle_unit: deg\nlinks:\n" % dof)
    origins = {link.name: link.origin for link in links}
    for link in links:
        out.append("  - name: %s\n" % link.name)
        if link.parent:
            out.append("    parent: %s\n" % link.parent)
        out.append("    joint: %s\n" % link.joint)
        if link.axis:
            out.append("    axis: %s\n" % vec(link.axis, 6))
        if link.axis2:
            out.append("    axis2: %s\n" % vec(link.axis2, 6))
        if link.parent:
            out.append("    offset: %s\n" % vec(sub(link.origin, origins[link.parent])))
        if link.default:
            out.append("    default: %s\n" % vec(link.default))
        if link.limits:
            out.append("    limits: [%s]\n" % ", ".join("[%s, %s]" % (num(lo), num(hi))
                                                      for lo, hi in link.limits))
        if link.capsule:
            a, b, r = link.capsule
            out.append("    capsule: {start: %s, end: %s, radius: %s}\n" %
                       (vec(sub(a, link.origin)), vec(sub(b, link.origin)), num(r)))
    out.append("markers:\n")
    out.extend(marker_lines(ORDER_40, markers, origins))
    return "".join(out)


def marker_lines(order, markers, origins):
    lines = []
    for name in order:
        link, p = markers[name]
        lines.append("  - {name: %s, link: %s, offset: %s}\n" % (name, link, vec(sub(p, origins[link]))))
    return lines


def markerset_yaml(title, comment, order, markers, origins):
    out = ["# %s\n" % title, "# Generated by models/generate.py; edit that script and rerun it.\n"]
    out.extend("# %s\n" % line if line else "#\n" for line in comment)
    out.append("format: mc.markerset\nformat_version: 1\nmarkers:\n")
    out.extend(marker_lines(order, markers, origins))
    return "".join(out)


# ----------------------------------------------------------------------------
# The CMU BVH skeleton (cgspeed conversion, cmu_131_01.bvh).

def read_bvh_rest(path):
    """{joint: (parent, offset in metres)} and the joint order, from HIERARCHY."""
    joints = {}
    order = []
    stack = []
    pending = None
    with open(path, "r") as f:
        for raw in f:
            tokens = raw.split()
            if not tokens:
                continue
            if tokens[0] == "MOTION":
                break
            if tokens[0] in ("ROOT", "JOINT"):
                pending = tokens[1]
                joints[pending] = [stack[-1] if stack else None, None]
                order.append(pending)
            elif tokens[0] == "End":
                pending = stack[-1] + "/End"
                joints[pending] = [stack[-1], None]
            elif tokens[0] == "{":
                stack.append(pending)
            elif tokens[0] == "}":
                stack.pop()
            elif tokens[0] == "OFFSET":
                joints[pending][1] = tuple(float(x) * BVH_METERS_PER_UNIT for x in tokens[1:4])
    positions = {}
    for name in list(order) + [k for k in joints if k.endswith("/End")]:
        parent, offset = joints[name]
        positions[name] = offset if parent is None else add(positions[parent], offset)
    return joints, order, positions


def bvh_markers(path):
    """{name: (link, rest position in metres, BVH axes)} for the CMU BVH skeleton.

    BVH axes at rest: +X the subject's left, +Y up, +Z forward. Markers are
    placed relative to the rest-pose segments: the legs of this skeleton splay
    out by about 20 degrees at rest (the CMU ASF's bone directions), so "out"
    for a thigh or shank is perpendicular to the bone in the X-Y plane.
    """
    joints, order, pos = read_bvh_rest(path)
    required = ["Hips", "LHipJoint", "LeftHip", "LeftKnee", "LeftAnkle", "LeftToe", "RHipJoint",
                "RightHip", "RightKnee", "RightAnkle", "RightToe", "lowerback", "Chest", "Chest2",
                "lowerneck", "Neck", "Head", "LeftCollar", "LeftShoulder", "LeftElbow",
                "LeftWrist", "lhand", "LFingers", "LThumb", "RightCollar", "RightShoulder",
                "RightElbow", "RightWrist", "rhand", "RFingers", "RThumb"]
    missing = [j for j in required if j not in pos]
    if missing:
        raise SystemExit("%s: the CMU skeleton lacks joints %s" % (path, ", ".join(missing)))
    m = {}
    up = (0.0, 1.0, 0.0)
    fwd = (0.0, 0.0, 1.0)
    for P, sgn, hip, knee, ankle, toe, collar, shoulder, elbow, wrist, hand, fingers in (
            ("L", 1.0, "LeftHip", "LeftKnee", "LeftAnkle", "LeftToe", "LeftCollar", "LeftShoulder",
             "LeftElbow", "LeftWrist", "lhand", "LFingers"),
            ("R", -1.0, "RightHip", "RightKnee", "RightAnkle", "RightToe", "RightCollar",
             "RightShoulder", "RightElbow", "RightWrist", "rhand", "RFingers")):
        lat = (sgn, 0.0, 0.0)
        # Pelvis: anterior and posterior iliac spines from the hip centre.
        h = pos[hip]
        m[P + "FWT"] = ("Hips", add(h, (sgn * 0.035, 0.07, 0.06)))
        m[P + "BWT"] = ("Hips", (sgn * 0.045, h[1] + 0.085, h[2] - 0.125))
        # Thigh and shank: out of the bone in the X-Y plane.
        for seg_from, seg_to, link in ((hip, knee, hip), (knee, ankle, knee)):
            d = normalize(sub(pos[seg_to], pos[seg_from]))
            out = normalize(cross(fwd, d)) if sgn > 0 else normalize(cross(d, fwd))
            if link == hip:
                m[P + "THI"] = (link, add(add(pos[seg_from], scale(sub(pos[seg_to], pos[seg_from]), 0.65)),
                                          add(scale(out, 0.075), scale(fwd, 0.035))))
                m[P + "KNE"] = (link, add(pos[seg_to], scale(out, 0.072)))
            else:
                m[P + "SHN"] = (link, add(add(pos[seg_from], scale(sub(pos[seg_to], pos[seg_from]), 0.55)),
                                          add(scale(out, 0.04), scale(fwd, 0.05))))
                m[P + "ANK"] = (link, add(pos[seg_to], scale(out, 0.07)))
        # Foot (the ankle joint's link): heel behind and below the ankle, toe
        # marker on the dorsum over the metatarsal heads (the LeftToe joint).
        a, t = pos[ankle], pos[toe]
        m[P + "HEE"] = (ankle, add(a, (0.0, -0.035, -0.085)))
        m[P + "TOE"] = (ankle, add(t, (-sgn * 0.01, 0.035, -0.01)))
        m[P + "MT5"] = (ankle, add(t, (sgn * 0.05, -0.005, -0.03)))
        # Arm: acromion on the collar link (its segment ends at the shoulder
        # joint), upper arm, lateral epicondyle, forearm, styloids (thumb
        # side is +Z: the thumbs point forward at rest), back of the hand.
        s, e, w = pos[shoulder], pos[elbow], pos[wrist]
        m[P + "SHO"] = (collar, add(s, (sgn * 0.005, 0.045, -0.01)))
        m[P + "UPA"] = (shoulder, add(add(s, scale(sub(e, s), 0.4)), add(scale(lat, 0.055), (0.0, 0.0, -0.025))))
        m[P + "ELB"] = (shoulder, add(e, add(scale(lat, 0.05), (0.0, 0.0, -0.01))))
        m[P + "FRM"] = (elbow, add(add(e, scale(sub(w, e), 0.45)), add(scale(lat, 0.03), (0.0, 0.0, -0.035))))
        m[P + "WRA"] = (elbow, add(w, (sgn * 0.01, 0.0, 0.04)))
        m[P + "WRB"] = (elbow, add(w, (sgn * 0.01, 0.0, -0.04)))
        m[P + "FIN"] = (hand, add(pos[hand], add(scale(sub(pos[fingers], pos[hand]), 1.0),
                                                    add(scale(lat, 0.03), (0.0, 0.0, 0.005)))))
    # Head: temples and the back of the head, from the Head joint (the top of
    # the neck) toward its End Site (the crown).
    hd = pos["Head"]
    crown = pos["Head/End"]
    mid = add(hd, scale(sub(crown, hd), 0.55))
    for P, sgn in (("L", 1.0), ("R", -1.0)):
        m[P + "FHD"] = ("Head", add(mid, (sgn * 0.065, 0.02, 0.085)))
        m[P + "BHD"] = ("Head", add(mid, (sgn * 0.055, -0.01, -0.1)))
    # Trunk: C7 at the top of the thorax behind, the jugular notch in front
    # (both on Chest2, the thorax's top link), T10 and the xiphoid on Chest.
    top = pos["lowerneck"]
    shoulders = scale(add(pos["LeftShoulder"], pos["RightShoulder"]), 0.5)
    c7_height = top[1] + 0.8 * (shoulders[1] - top[1])
    m["C7"] = ("Chest2", (top[0], c7_height, top[2] - 0.085))
    m["CLAV"] = ("Chest2", (top[0], c7_height - 0.03, top[2] + 0.085))
    chest, chest2 = pos["Chest"], pos["Chest2"]
    low = add(chest, scale(sub(chest2, chest), 0.45))
    m["T10"] = ("Chest", add(low, (0.0, 0.0, -0.1)))
    m["STRN"] = ("Chest", add(low, (0.0, 0.02, 0.11)))
    return m, pos, order


def bvh_capsules(path):
    """The capsules ModelFromBvh gives the skeleton (formats/subject/bvh.h):
    from the joint to its farthest child's offset (or End Site), radius 0.15 of
    that length; none for a zero length. World = rest pose, BVH axes."""
    joints, order, pos = read_bvh_rest(path)
    capsules = {}
    for name in order:
        children = [k for k, (parent, _) in joints.items() if parent == name]
        if not children:
            continue
        far = max(children, key=lambda k: norm(joints[k][1]))
        length = norm(joints[far][1])
        if length > 0:
            capsules[name] = (pos[name], pos[far], 0.15 * length)
    return capsules


# ----------------------------------------------------------------------------
# Camera rigs.

def look_at_rotation(centre, target):
    """world_from_camera rotation (rows) for a camera at centre looking at target,
    x right, y down, z forward (OpenCV), with no roll (x horizontal)."""
    z = normalize(sub(target, centre))
    x = normalize(cross(z, (0.0, 0.0, 1.0)))
    y = cross(z, x)
    # Columns are the camera axes in the world; rows of the matrix:
    return [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]]


def lcg(seed):
    """A deterministic pseudo-random sequence in [0, 1), the same everywhere."""
    state = seed
    while True:
        state = (state * 6364136223846793005 + 1442695040888963407) % (1 << 64)
        yield (state >> 11) / float(1 << 53)


def project(cam, p):
    """Pixel of world point p (OpenCV model), or None behind the camera."""
    R = cam["R"]
    d = sub(p, cam["C"])
    # camera_from_world = transpose(R): x_c = R^T (p - C)
    xc = [R[0][i] * d[0] + R[1][i] * d[1] + R[2][i] * d[2] for i in range(3)]
    if xc[2] <= 1e-9:
        return None
    x, y = xc[0] / xc[2], xc[1] / xc[2]
    k1, k2, p1, p2, k3 = cam["dist"]
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return (cam["fx"] * xd + cam["cx"], cam["fy"] * yd + cam["cy"])


def volume_corners(vmin, vmax):
    return [(x, y, z) for x in (vmin[0], vmax[0]) for y in (vmin[1], vmax[1]) for z in (vmin[2], vmax[2])]


def build_rig(spec):
    rnd = lcg(spec["seed"])
    n = spec["count"]
    w, h = spec["image_size"]
    corners = volume_corners(spec["min"], spec["max"])
    cams = []
    for i in range(n):
        az = math.radians(spec["azimuth0_deg"] + 360.0 * i / n + (next(rnd) - 0.5) * 4.0)
        radius = spec["radius"] + (next(rnd) - 0.5) * 0.2
        height = spec["heights"][i % len(spec["heights"])] + (next(rnd) - 0.5) * 0.1
        # Positions and aim points rounded to 0.1 mm: what follows is exact
        # arithmetic and sqrt, the same on every machine.
        centre = (round(radius * math.cos(az), 4), round(radius * math.sin(az), 4), round(height, 4))
        target = (round((next(rnd) - 0.5) * 0.2, 4), round((next(rnd) - 0.5) * 0.2, 4),
                  round(spec["aim_height"] + (next(rnd) - 0.5) * 0.1, 4))
        cams.append({
            "id": "cam%02d" % (i + 1),
            "serial": "%s%02d" % (spec["serial_prefix"], i + 1),
            "C": centre,
            "R": look_at_rotation(centre, target),
            "cx": round((w - 1) / 2.0 + (next(rnd) - 0.5) * 12.0, 2),
            "cy": round((h - 1) / 2.0 + (next(rnd) - 0.5) * 12.0, 2),
            "dist": [round(spec["k1"][0] + next(rnd) * (spec["k1"][1] - spec["k1"][0]), 4),
                     round(spec["k2"][0] + next(rnd) * (spec["k2"][1] - spec["k2"][0]), 4),
                     round((next(rnd) - 0.5) * 8e-4, 5), round((next(rnd) - 0.5) * 8e-4, 5), 0.0],
            "f_jitter": 1.0 + (next(rnd) - 0.5) * 0.01,
            "aspect": 1.0 + (next(rnd) - 0.5) * 0.002,
        })
    # One lens model for the rig: the focal length at which the whole volume
    # fits in every image with `margin` of the image size to spare, rounded
    # down to 10 px; each camera then differs from it by +-0.5 %.
    f = 1e9
    margin = spec["margin"]
    for cam in cams:
        lo_x, hi_x = margin * w - 0.5, (1 - margin) * w - 0.5
        lo_y, hi_y = margin * h - 0.5, (1 - margin) * h - 0.5
        # Distortion only pulls points in (k1 < 0), so the undistorted pinhole
        # bound is the safe one; the projection check below uses the full model.
        for p in corners:
            R = cam["R"]
            d = sub(p, cam["C"])
            xc = [R[0][i] * d[0] + R[1][i] * d[1] + R[2][i] * d[2] for i in range(3)]
            x, y = xc[0] / xc[2], xc[1] / xc[2]
            if x > 0:
                f = min(f, (hi_x - cam["cx"]) / x / 1.005)
            elif x < 0:
                f = min(f, (lo_x - cam["cx"]) / x / 1.005)
            if y > 0:
                f = min(f, (hi_y - cam["cy"]) / y / 1.005)
            elif y < 0:
                f = min(f, (lo_y - cam["cy"]) / y / 1.005)
    f = math.floor(f / 10.0) * 10.0
    for cam in cams:
        # f_jitter and aspect stay within +-0.5 % and +-0.1 %: never past
        # f * 1.005, the bound the margin above allowed for.
        cam["fx"] = round(min(f * cam["f_jitter"], f * 1.005), 2)
        cam["fy"] = round(min(cam["fx"] * cam["aspect"], f * 1.005), 2)
    return cams, f


def check_rig(title, spec, cams):
    problems = []
    w, h = spec["image_size"]
    vmin, vmax = spec["min"], spec["max"]
    for cam in cams:
        R = cam["R"]
        cols = [[R[r][c] for r in range(3)] for c in range(3)]
        for a in range(3):
            for b in range(3):
                want = 1.0 if a == b else 0.0
                if abs(dot(cols[a], cols[b]) - want) > 1e-12:
                    problems.append("%s %s: rotation not orthonormal" % (title, cam["id"]))
        if abs(dot(cross(cols[0], cols[1]), cols[2]) - 1.0) > 1e-12:
            problems.append("%s %s: rotation determinant is not +1" % (title, cam["id"]))
        c = cam["C"]
        if all(vmin[i] <= c[i] <= vmax[i] for i in range(3)):
            problems.append("%s %s: camera inside the capture volume" % (title, cam["id"]))
        for p in volume_corners(vmin, vmax):
            px = project(cam, p)
            if px is None or not (0 <= px[0] <= w - 1 and 0 <= px[1] <= h - 1):
                problems.append("%s %s: volume corner %s projects to %s, outside the image" %
                                (title, cam["id"], p, px))
    return problems


RIGS = {
    "studio10": {
        "title": "studio10: the seed paper's studio",
        "count": 10, "image_size": (1024, 1024), "frame_rate_hz": 30,
        "min": (-1.5, -1.5, 0.0), "max": (1.5, 1.5, 2.0),
        "radius": 4.0, "heights": (1.0, 2.5), "azimuth0_deg": 18.0, "aim_height": 1.0,
        "k1": (-0.1, -0.05), "k2": (0.0, 0.02), "margin": 0.03,
        "serial_prefix": "GV10-", "seed": 10,
        "comment": [
            "10 grayscale cameras of 1 MP (1024 x 1024), externally triggered at 30 fps,",
            "around a 3 m x 3 m x 2 m capture volume: after the seed paper's studio.",
            "Cameras on a ring of radius ~4 m, at heights alternating ~1.0 m and ~2.5 m,",
            "aimed near the volume centre (0, 0, 1); one lens model whose focal length",
            "keeps the whole volume inside every image (3 % margin); mild barrel distortion.",
        ],
    },
    "studio16": {
        "title": "studio16: a larger 16-camera studio",
        "count": 16, "image_size": (2048, 1088), "frame_rate_hz": 120,
        "min": (-2.0, -2.0, 0.0), "max": (2.0, 2.0, 2.2),
        "radius": 5.5, "heights": (1.0, 2.8), "azimuth0_deg": 11.25, "aim_height": 1.1,
        "k1": (-0.1, -0.05), "k2": (0.0, 0.02), "margin": 0.03,
        "serial_prefix": "GV16-", "seed": 16,
        "comment": [
            "16 grayscale cameras of 2 MP (2048 x 1088) at 120 fps around a",
            "4 m x 4 m x 2.2 m capture volume. Cameras on a ring of radius ~5.5 m, at",
            "heights alternating ~1.0 m and ~2.8 m, aimed near (0, 0, 1.1); one lens",
            "model whose focal length keeps the whole volume inside every image (3 %",
            "margin); mild barrel distortion.",
        ],
    },
}


def rig_yaml(name, spec, cams, f):
    out = ["# %s\n" % spec["title"],
           "# Generated by models/generate.py; edit that script and rerun it.\n"]
    out.extend("# %s\n" % line for line in spec["comment"])
    out.append("# Nominal focal length %s px. Camera frame: x right, y down, z forward\n" % num(f, 2))
    out.append("# (OpenCV); world_from_camera rotation rows, whose columns are the camera axes\n")
    out.append("# in the world; translation is the camera centre.\n")
    out.append("format: mc.calibration\nformat_version: 1\nup_axis: z\n")
    out.append("frame_rate_hz: %d\n" % spec["frame_rate_hz"])
    out.append("capture_volume:\n  min: %s\n  max: %s\n" % (vec(spec["min"]), vec(spec["max"])))
    out.append("cameras:\n")
    w, h = spec["image_size"]
    for cam in cams:
        out.append("  - id: %s\n" % cam["id"])
        out.append("    serial: \"%s\"\n" % cam["serial"])
        out.append("    image_size: [%d, %d]\n" % (w, h))
        out.append("    intrinsics: {fx: %s, fy: %s, cx: %s, cy: %s}\n" %
                   (num(cam["fx"], 2), num(cam["fy"], 2), num(cam["cx"], 2), num(cam["cy"], 2)))
        out.append("    distortion: [%s]\n" % ", ".join(num(v, 5) for v in cam["dist"]))
        out.append("    world_from_camera:\n")
        out.append("      rotation: [%s]\n" % ", ".join(
            "[%s]" % ", ".join("%.17g" % (v + 0.0) for v in row) for row in cam["R"]))
        out.append("      translation: %s\n" % vec(cam["C"]))
    return "".join(out)


# ----------------------------------------------------------------------------

def generate(bvh_path):
    """{file name: text} and a list of problems."""
    files = {}
    problems = []
    for dof in (20, 34, 41, 115):
        links = build_human(dof)
        markers = human_markers(dof, links)
        origins = {link.name: link.origin for link in links}
        capsules = {link.name: link.capsule for link in links if link.capsule}
        problems += check_markers("human%d" % dof, markers, capsules)
        files["human%d.yaml" % dof] = model_yaml(dof, links, markers)
        for count, order in ((40, ORDER_40), (20, ORDER_20)):
            comment = [
                "The %d-marker set for human%d (formats/SPEC.md, mc.markerset):" % (count, dof),
                ("the CMU 41-marker placement without RBAC." if count == 40 else
                 "a subset of the 40-marker set (see models/README.md)."),
                "Offsets: marker_in_link in metres; link frames as in human%d.yaml." % dof,
            ]
            files["human%d.markers%d.yaml" % (dof, count)] = markerset_yaml(
                "human%d.markers%d" % (dof, count), comment, order, markers, origins)
    if bvh_path and os.path.exists(bvh_path):
        markers, pos, order = bvh_markers(bvh_path)
        problems += check_markers("cmu_bvh", markers, bvh_capsules(bvh_path),
                                  surface_range=(0.005, 0.2))
        problems += check_markers("cmu_bvh (20)", {k: markers[k] for k in ORDER_20}, None)
        origins = {name: pos[name] for name in order}
        for count, sel in ((40, ORDER_40), (20, ORDER_20)):
            comment = [
                "The %d-marker set for the CMU BVH skeleton (cgspeed conversion, e.g." % count,
                "cmu_131_01.bvh: Hips LHipJoint LeftHip LeftKnee LeftAnkle LeftToe RHipJoint RightHip",
                "RightKnee RightAnkle RightToe lowerback Chest Chest2 lowerneck Neck Head LeftCollar",
                "LeftShoulder LeftElbow LeftWrist lhand LFingers LThumb RightCollar RightShoulder",
                "RightElbow RightWrist rhand RFingers RThumb). Each BVH joint is a link of the same",
                "name (formats/subject/bvh.h, ModelFromBvh); a link's frame is the joint's frame and",
                "its segment runs toward the child's OFFSET.",
                "",
                "Offsets are in metres in the link frame, i.e. in BVH axes (at rest: +X the",
                "subject's left, +Y up, +Z forward; ModelFromBvh's world_up z rotates only the",
                "root, so link frames keep these axes). Assumed unit: %s m per BVH unit" % num(BVH_METERS_PER_UNIT),
                "(BvhImportOptions::meters_per_unit; CMU's exact 0.056444 moves markers < 1 %).",
                "Placed from the file's rest pose: the legs splay out ~20 degrees at rest, so thigh",
                "and shank markers sit out of the bone in the X-Y plane. Links with markers: Hips,",
                "LeftHip/RightHip (thigh), LeftKnee/RightKnee (shank), LeftAnkle/RightAnkle (foot),",
                "Chest, Chest2, Head, LeftCollar/RightCollar (acromion), LeftShoulder/RightShoulder",
                "(upper arm), LeftElbow/RightElbow (forearm), lhand/rhand (hand).",
                ("The CMU 41-marker placement without RBAC." if count == 40 else
                 "The 20-marker subset of the 40 (see models/README.md)."),
            ]
            files["cmu_bvh.markers%d.yaml" % count] = markerset_yaml(
                "cmu_bvh.markers%d" % count, comment, sel, markers, origins)
    for name, spec in RIGS.items():
        cams, f = build_rig(spec)
        problems += check_rig(name, spec, cams)
        files[name + ".yaml"] = rig_yaml(name, spec, cams, f)
    return files, problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true",
                        help="compare with the files in models/ instead of writing; exit 1 on a difference")
    parser.add_argument("--bvh", default=DEFAULT_BVH,
                        help="the CMU BVH whose HIERARCHY places the cmu_bvh markers (default: %(default)s)")
    parser.add_argument("--out", default=HERE, help="output directory (default: this script's)")
    args = parser.parse_args()
    files, problems = generate(args.bvh)
    for p in problems:
        print("generate.py: " + p, file=sys.stderr)
    if problems:
        return 1
    if not os.path.exists(args.bvh):
        print("generate.py: %s is absent: cmu_bvh.markers*.yaml left as they are" % args.bvh,
              file=sys.stderr)
    stale = []
    for name in sorted(files):
        path = os.path.join(args.out, name)
        if args.check:
            try:
                with open(path, "r") as f:
                    current = f.read()
            except OSError:
                current = None
            if current != files[name]:
                stale.append(name)
        else:
            tmp = path + ".tmp"
            with open(tmp, "w") as f:
                f.write(files[name])
            os.replace(tmp, path)
    if args.check:
        for name in stale:
            print("generate.py: %s differs from what generate.py writes" % name, file=sys.stderr)
        return 1 if stale else 0
    print("generate.py: wrote %d files to %s" % (len(files), args.out), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
