# A ChArUco board of 7 x 5 squares of 40 mm with 30 mm 4x4 ArUco markers.
format: mc.board
format_version: 1
type: charuco
columns: 7
rows: 5
square_size: 0.04
marker_size: 0.03
dictionary: DICT_4X4_50
