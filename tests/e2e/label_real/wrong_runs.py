#!/usr/bin/python3
# Where a labeling went wrong, marker by marker: runs of frames in which a
# marker holds another marker's point (WRONG, with whose, and how far the
# held point lay from the marker's true one: a ghost a few mm off is a second
# reconstruction of the marker, as pycgm_movement's right heel has) or is
# unlabeled while its point is there (unlab). Needs the points file with /truth
# (mc-synth, or mc-import --as-points); mc-eval gives the totals.
#
#   /usr/bin/python3 tests/e2e/label_real/wrong_runs.py t.labels.h5 t.m3d.h5
import sys, h5py, numpy as np
lab = h5py.File(sys.argv[1], 'r'); pts = h5py.File(sys.argv[2], 'r')
names = list(lab['labels/marker_names'].asstr()[:])
tnames = list(pts['truth/marker_names'].asstr()[:])
pi = lab['labels/point_index'][:]
off = pts['points/offsets'][:]; pm = pts['truth/point_marker'][:]
pos = pts['points/position'][:]; true_pos = pts['truth/marker_position'][:]
T, M = pi.shape
wrong = np.zeros((T, M), dtype=int)  # 0 ok, 1 wrong (holds another marker's point / ghost), 2 unlabeled but visible
visible = np.zeros((T, M), bool)
for t in range(T):
    fr = pm[off[t]:off[t+1]]
    for p, tm in enumerate(fr):
        if tm >= 0 and tnames[tm] in names: visible[t, names.index(tnames[tm])] = True
    for m in range(M):
        p = pi[t, m]
        if p < 0:
            wrong[t, m] = 2 if visible[t, m] else 0
        else:
            tm = fr[p]
            wrong[t, m] = 0 if (tm >= 0 and tnames[tm] == names[m]) else 1
print('frames', T, 'visible', visible.sum(), 'wrong', (wrong == 1).sum(), 'unlabeled', (wrong == 2).sum())
for m in range(M):
    t = 0
    while t < T:
        if wrong[t, m] == 0: t += 1; continue
        k = wrong[t, m]; s = t
        while t < T and wrong[t, m] == k: t += 1
        held = ''
        if k == 1:
            p = pi[s, m]; tm = pm[off[s] + p]; held = tnames[tm] if tm >= 0 else 'ghost'
            d = [np.linalg.norm(pos[off[u] + pi[u, m]] - true_pos[u, tnames.index(names[m])]) * 1e3
                 for u in range(s, t) if visible[u, m]]
            held += ' %.0f-%.0f mm off' % (min(d), max(d)) if d else ' (own point dropped)'
        print('%-6s %s frames %d-%d (%d) %s' % (names[m], 'WRONG' if k == 1 else 'unlab', s, t - 1, t - s, held))
