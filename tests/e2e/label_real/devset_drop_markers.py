#!/usr/bin/python3
# Leaves markers out of a TRC file (as mc-export writes it: tab-separated, three
# columns a marker): markers not on the body (start blocks, a reference
# "OFFSET") or virtual ones (computed joint centres) that no camera would see.
#
#   devset_drop_markers.py IN.trc OUT.trc NAME[,NAME...]
import sys

src, dst, names = sys.argv[1], sys.argv[2], set(sys.argv[3].split(','))
lines = open(src).read().split('\n')
head = lines[3].split('\t')  # Frame# Time NAME '' '' NAME ...
markers = [head[i] for i in range(2, len(head), 3)]
missing = names - set(markers)
if missing:
    sys.exit('%s: no marker %s (it has %s)' % (src, ', '.join(sorted(missing)), ' '.join(markers)))
keep = [i for i, n in enumerate(markers) if n not in names]
out = lines[:2]
meta = lines[2].split('\t')
meta[3] = str(len(keep))  # NumMarkers
out.append('\t'.join(meta))
out.append('\t'.join(head[:2] + sum(([markers[i], '', ''] for i in keep), [])))
out.append('\t'.join(['', ''] + sum((['X%d' % (k + 1), 'Y%d' % (k + 1), 'Z%d' % (k + 1)]
                                     for k in range(len(keep))), [])))
for line in lines[5:]:
    f = line.split('\t')
    if len(f) < 2:
        out.append(line)
        continue
    out.append('\t'.join(f[:2] + sum((f[2 + 3 * i:5 + 3 * i] for i in keep), [])))
open(dst, 'w').write('\n'.join(out))
