format: mc.floor
format_version: 1
markers:
  - {name: origin, position: [0, 0, 0]}
  - {name: x_axis, position: [0.5, 0, 0]}
  - {name: y_axis, position: [0, 0.4, 0]}
