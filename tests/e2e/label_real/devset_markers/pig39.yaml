# Plug-in Gait full body, 39 markers (UPA and FRM included): pyCGM SampleData/Test_Files/Movement_trial.c3d
# Links from the marker names (human41's links); offsets from human41.plugin_gait.yaml /
# human41.markers40.yaml where the name and link match, else left out (mc-calibrate
# subject places them from the trial's own labels).
format: mc.markerset
format_version: 1
markers:
  - {name: LBHD, link: head, offset: [-0.07, 0.055, 0.07]}
  - {name: T10, link: spine, offset: [-0.085, 0, 0.21]}
  - {name: CLAV, link: chest, offset: [0.115, 0, 0.155]}
  - {name: STRN, link: spine, offset: [0.185, 0, 0.22]}
  - {name: RBAK, link: chest, offset: [-0.1, -0.09, 0.1]}
  - {name: LSHO, link: clavicle_l, offset: [-0.07, 0.165, 0.035]}
  - {name: LUPA, link: shoulder_l, offset: [-0.015, 0.06, -0.15]}
  - {name: LELB, link: shoulder_l, offset: [-0.005, 0.055, -0.31]}
  - {name: LFRM, link: elbow_l, offset: [-0.045, 0.02, -0.1]}
  - {name: LWRA, link: elbow_l, offset: [0.045, 0.005, -0.245]}
  - {name: LWRB, link: elbow_l, offset: [-0.045, 0.005, -0.245]}
  - {name: LFIN, link: wrist_l, offset: [0.03, 0.027, -0.085]}
  - {name: RSHO, link: clavicle_r, offset: [-0.07, -0.165, 0.035]}
  - {name: RUPA, link: shoulder_r, offset: [-0.015, -0.06, -0.15]}
  - {name: RELB, link: shoulder_r, offset: [-0.005, -0.055, -0.31]}
  - {name: RFRM, link: elbow_r, offset: [-0.045, -0.02, -0.1]}
  - {name: RWRA, link: elbow_r, offset: [0.045, -0.005, -0.245]}
  - {name: RWRB, link: elbow_r, offset: [-0.045, -0.005, -0.245]}
  - {name: RFIN, link: wrist_r, offset: [0.03, -0.027, -0.085]}
  - {name: LASI, link: pelvis, offset: [0.06, 0.12, 0.025]}
  - {name: RASI, link: pelvis, offset: [0.06, -0.12, 0.025]}
  - {name: LPSI, link: pelvis, offset: [-0.125, 0.05, 0.04]}
  - {name: RPSI, link: pelvis, offset: [-0.125, -0.05, 0.04]}
  - {name: LTHI, link: hip_l, offset: [0.04, 0.07, -0.28]}
  - {name: LKNE, link: hip_l, offset: [0, 0.062, -0.42]}
  - {name: LTIB, link: knee_l, offset: [0.01, 0.06, -0.2]}
  - {name: LANK, link: knee_l, offset: [-0.005, 0.055, -0.4]}
  - {name: LTOE, link: ankle_l, offset: [0.13, -0.01, 0.005]}
  - {name: RTHI, link: hip_r, offset: [0.04, -0.07, -0.28]}
  - {name: RKNE, link: hip_r, offset: [0, -0.062, -0.42]}
  - {name: RTIB, link: knee_r, offset: [0.01, -0.06, -0.2]}
  - {name: RANK, link: knee_r, offset: [-0.005, -0.055, -0.4]}
  - {name: RHEE, link: ankle_r, offset: [-0.09, 0, -0.035]}
  - {name: RTOE, link: ankle_r, offset: [0.13, 0.01, 0.005]}
  - {name: RBHD, link: head, offset: [-0.07, -0.055, 0.07]}
  - {name: LFHD, link: head, offset: [0.095, 0.065, 0.095]}
  - {name: RFHD, link: head, offset: [0.095, -0.065, 0.095]}
  - {name: C7, link: chest, offset: [-0.06, 0, 0.2]}
  - {name: LHEE, link: ankle_l, offset: [-0.09, 0, -0.035]}
