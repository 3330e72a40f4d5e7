#!/usr/bin/python3
# Whose label breaks the rigid geometry where a relabeling disagrees with the
# source's labels: for every marker-frame mc-eval would score wrong (labeled
# more than GATE from the source's position) or unlabeled while the source's
# point is there, the marker's distances to the other markers of its link
# (the model's links) are compared with the source's own distances over the
# trial (per pair: the median over all frames, so the reference does not
# depend on a calibration), once with the source's positions and once with
# ours. A label is implausible where its median distance error over the
# link's other markers exceeds max(MIN_MM, 3 x the pair's spread in the
# source, 1.4826 x MAD), or where it lies more than 0.15 m beyond the
# source's usual distance from most of its neighbours (markers on any link
# with a median distance under 0.3 m: a toe's label on a wrist point while the
# foot's other markers are hidden). Counts go to stdout, one line per class, then the
# markers with the most marker-frames of each class.
#
#   /usr/bin/python3 tests/e2e/label_real/source_geometry.py t.labels.h5 t.m3d.h5 [GATE_MM=15] [MIN_MM=10]
#
# Classes of a wrong marker-frame: src-implausible (the source's label breaks
# the geometry, ours keeps it), ours-implausible (the reverse), both, neither
# (both keep it: the geometry cannot say), no-reference (no other marker of the
# link labeled in that frame). Unlabeled marker-frames: src-implausible or not.
# A wrong marker-frame whose source point is what we labeled another marker
# with, and that marker's source point what we labeled this one with, is also
# counted as an exchange of two source labels.
import re
import sys

import h5py
import numpy as np

lab = h5py.File(sys.argv[1], 'r')
pts = h5py.File(sys.argv[2], 'r')
gate = float(sys.argv[3]) / 1e3 if len(sys.argv) > 3 else 0.015
min_err = float(sys.argv[4]) / 1e3 if len(sys.argv) > 4 else 0.010

names = list(lab['labels/marker_names'].asstr()[:])
model = lab['model'][()]
model = model.decode() if isinstance(model, bytes) else model
link_of = {}
in_markers = False
for line in model.splitlines():
    if re.match(r'^markers:', line):
        in_markers = True
        continue
    if in_markers and re.match(r'^\S', line):
        in_markers = False
    m = re.match(r'^\s*- \{name: ([^,}]+), link: ([^,}]+)', line) if in_markers else None
    if m:
        link_of[m.group(1).strip()] = m.group(2).strip()
M = len(names)
ours = lab['labels/position'][:]  # T x M x 3, NaN unlabeled
T = ours.shape[0]
tnames = list(pts['truth/marker_names'].asstr()[:])
tpos = pts['truth/marker_position'][:]
src = np.full((T, M, 3), np.nan)
for m, n in enumerate(names):
    if n in tnames:
        src[:, m] = tpos[:, tnames.index(n)]
# Visible: the source's point is among the frame's points.
off = pts['points/offsets'][:]
pm = pts['truth/point_marker'][:]
visible = np.zeros((T, M), bool)
tm_to_m = {tnames.index(n): m for m, n in enumerate(names) if n in tnames}
for t in range(T):
    for tm in pm[off[t]:off[t + 1]]:
        if tm in tm_to_m:
            visible[t, tm_to_m[tm]] = True

partners = [[o for o in range(M) if o != m and link_of.get(names[o]) == link_of.get(names[m])
             and names[m] in link_of] for m in range(M)]
# The source's distance of every pair of a link, per frame; its median and spread.
ref = {}
for m in range(M):
    for o in partners[m]:
        d = np.linalg.norm(src[:, m] - src[:, o], axis=1)
        d = d[~np.isnan(d)]
        if len(d) < 10:
            continue
        med = np.median(d)
        ref[m, o] = (med, max(min_err, 3 * 1.4826 * np.median(np.abs(d - med))))


# Neighbours on any link (the source's median distance under REACH_M): a label
# farther than REACH_OFF_M beyond that median from most of them is off its
# body part (a toe's label on a wrist point, the foot's own markers hidden).
REACH_M, REACH_OFF_M = 0.3, 0.15
near = {}
for m in range(M):
    for o in range(M):
        if o == m:
            continue
        d = np.linalg.norm(src[:, m] - src[:, o], axis=1)
        d = d[~np.isnan(d)]
        if len(d) >= 10 and np.median(d) < REACH_M:
            near.setdefault(m, []).append((o, np.median(d)))


def error(pos, t, m):
    """Whether marker m's label in frame t breaks the geometry: the median
    over the link's other markers of |distance - reference| over the pair's
    limit, or most neighbours REACH_OFF_M farther than usual; None without
    a labeled partner."""
    if np.isnan(pos[t, m, 0]):
        return None
    errs, limits, off_reach = [], [], []
    for o in partners[m]:
        if (m, o) not in ref or np.isnan(pos[t, o, 0]):
            continue
        med, limit = ref[m, o]
        errs.append(abs(np.linalg.norm(pos[t, m] - pos[t, o]) - med))
        limits.append(limit)
    for o, med in near.get(m, []):
        if not np.isnan(pos[t, o, 0]):
            off_reach.append(np.linalg.norm(pos[t, m] - pos[t, o]) - med > REACH_OFF_M)
    if not errs and not off_reach:
        return None
    rigid_bad = bool(errs) and np.median(errs) > np.median(limits)
    reach_bad = bool(off_reach) and np.mean(off_reach) > 0.5
    return rigid_bad or reach_bad


counts = {}
per_marker = {}
exchanges = 0


def count(kind, m):
    counts[kind] = counts.get(kind, 0) + 1
    per_marker.setdefault(kind, {})
    per_marker[kind][names[m]] = per_marker[kind].get(names[m], 0) + 1


for t in range(T):
    for m in range(M):
        if not visible[t, m]:
            continue
        labeled = not np.isnan(ours[t, m, 0])
        if labeled and np.linalg.norm(ours[t, m] - src[t, m]) <= gate:
            continue
        s_bad = error(src, t, m)
        if not labeled:
            count('unlabeled ' + ('no-reference' if s_bad is None else
                                  'src-implausible' if s_bad else 'src-plausible'), m)
            continue
        o_bad = error(ours, t, m)
        if s_bad is None or o_bad is None:
            kind = 'no-reference'
        elif s_bad and not o_bad:
            kind = 'src-implausible'
        elif o_bad and not s_bad:
            kind = 'ours-implausible'
        else:
            kind = 'both' if s_bad else 'neither'
        count('wrong ' + kind, m)
        # An exchange: our label of m on the source's point of o, ours of o on m's.
        d = np.linalg.norm(src[t] - ours[t, m], axis=1)
        o = int(np.nanargmin(d)) if not np.all(np.isnan(d)) else -1
        if (o >= 0 and o != m and d[o] <= gate and not np.isnan(ours[t, o, 0])
                and np.linalg.norm(ours[t, o] - src[t, m]) <= gate):
            exchanges += 1

wrong = sum(v for k, v in counts.items() if k.startswith('wrong'))
unlab = sum(v for k, v in counts.items() if k.startswith('unlabeled'))
print('visible %d wrong %d unlabeled %d (gate %.0f mm, limit >= %.0f mm)' % (
    visible.sum(), wrong, unlab, 1e3 * gate, 1e3 * min_err))
for k in sorted(counts):
    top = sorted(per_marker[k].items(), key=lambda kv: -kv[1])[:6]
    print('%-28s %6d  %s' % (k, counts[k], ' '.join('%s:%d' % kv for kv in top)))
print('%-28s %6d' % ('wrong in exchanged pairs', exchanges))
