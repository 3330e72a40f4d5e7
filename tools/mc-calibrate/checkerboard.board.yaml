# A 10 x 7-square checkerboard: 9 x 6 inner corners of 25 mm.
format: mc.board
format_version: 1
type: checkerboard
columns: 9
rows: 6
square_size: 0.025
