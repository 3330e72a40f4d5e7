# An asymmetric 500 mm calibration wand: three 14 mm markers on a rod, the
# middle one 200 mm from the first (mc-calibrate cameras --wand; formats/SPEC.md).
format: mc.wand
format_version: 1
markers:
  - {name: end_a, position: 0}
  - {name: middle, position: 0.2}
  - {name: end_b, position: 0.5}
marker_diameter: 0.014
