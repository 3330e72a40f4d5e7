# Plug-in Gait upper body (27 markers, FRA for FRM): BTKData Input/C3DSamples/others/shd01.c3d
# Links from the marker names (human41's links); offsets from human41.plugin_gait.yaml /
# human41.markers40.yaml where the name and link match, else left out (mc-calibrate
# subject places them from the trial's own labels).
format: mc.markerset
format_version: 1
markers:
  - {name: RASI, link: pelvis, offset: [0.06, -0.12, 0.025]}
  - {name: RELB, link: shoulder_r, offset: [-0.005, -0.055, -0.31]}
  - {name: RUPA, link: shoulder_r, offset: [-0.015, -0.06, -0.15]}
  - {name: RPSI, link: pelvis, offset: [-0.125, -0.05, 0.04]}
  - {name: STRN, link: spine, offset: [0.185, 0, 0.22]}
  - {name: LPSI, link: pelvis, offset: [-0.125, 0.05, 0.04]}
  - {name: RFRA, link: elbow_r}
  - {name: T10, link: spine, offset: [-0.085, 0, 0.21]}
  - {name: RSHO, link: clavicle_r, offset: [-0.07, -0.165, 0.035]}
  - {name: RBAK, link: chest, offset: [-0.1, -0.09, 0.1]}
  - {name: CLAV, link: chest, offset: [0.115, 0, 0.155]}
  - {name: RWRA, link: elbow_r, offset: [0.045, -0.005, -0.245]}
  - {name: RFIN, link: wrist_r, offset: [0.03, -0.027, -0.085]}
  - {name: RWRB, link: elbow_r, offset: [-0.045, -0.005, -0.245]}
  - {name: C7, link: chest, offset: [-0.06, 0, 0.2]}
  - {name: LELB, link: shoulder_l, offset: [-0.005, 0.055, -0.31]}
  - {name: LUPA, link: shoulder_l, offset: [-0.015, 0.06, -0.15]}
  - {name: LWRA, link: elbow_l, offset: [0.045, 0.005, -0.245]}
  - {name: LSHO, link: clavicle_l, offset: [-0.07, 0.165, 0.035]}
  - {name: RBHD, link: head, offset: [-0.07, -0.055, 0.07]}
  - {name: LBHD, link: head, offset: [-0.07, 0.055, 0.07]}
  - {name: LFRA, link: elbow_l}
  - {name: RFHD, link: head, offset: [0.095, -0.065, 0.095]}
  - {name: LFHD, link: head, offset: [0.095, 0.065, 0.095]}
  - {name: LWRB, link: elbow_l, offset: [-0.045, 0.005, -0.245]}
  - {name: LASI, link: pelvis, offset: [0.06, 0.12, 0.025]}
  - {name: LFIN, link: wrist_l, offset: [0.03, 0.027, -0.085]}
