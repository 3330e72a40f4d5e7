# An L-frame lying on the floor: 14 mm markers (centres 7 mm up) at the
# origin, along +x and along +y, plus one on the long arm so that the frame
# cannot be matched mirrored (mc-calibrate cameras --floor; formats/SPEC.md).
format: mc.floor
format_version: 1
markers:
  - {name: origin, position: [0, 0, 0.007]}
  - {name: x_near, position: [0.25, 0, 0.007]}
  - {name: x_far, position: [0.6, 0, 0.007]}
  - {name: y_axis, position: [0, 0.4, 0.007]}
