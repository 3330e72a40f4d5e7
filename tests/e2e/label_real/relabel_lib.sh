# The relabel evaluation's steps, shared by figures.sh and devset.sh (source it
# after setting $bin): a labeled C3D/TRC imported as damaged points, mc-label's
# output scored by mc-eval against the file's own labels.

# The damage of issue 9 and 21: labels stripped, points shuffled per frame, 5 %
# dropped, 3 % ghosts (uniform in the frame's bounding box + 0.3 m).
relabel_damage_args() {  # seed
  echo --as-points --shuffle --seed "$1" --drop-fraction 0.05 --ghost-fraction 0.03
}

# mc-eval's figures of a labels file, one line: correct % (of the visible
# marker-frames), wrong, unlabeled, swaps, longest swap, wrong while unseen,
# correct % of the marker-frames with a point.
relabel_eval() {  # labels.h5
  "$bin/mc-eval" --json "$1" 2>/dev/null | /usr/bin/python3 -c "
import json, sys; j = json.load(sys.stdin)
print('%.3f %d %d %d %d %d %.3f' % (100 * j['correct_rate'], j['wrong'], j['unlabeled'], j['swaps'],
      j['swap_max_frames'], j['wrong_unseen'], 100 * j['correct_rate_with_point']))"
}

# Why mc-label wrote nothing: the first line of its error, without the path.
relabel_failure() {  # stderr file
  grep -m1 -i 'error' "$1" | sed 's/^[^:]*: error: //; s/^[^ ]*\.h5: //' | cut -c1-160
}
