# 53-marker full-body set (ARIEL, front/back shoulder, inner/outer wrist and hand, medial knee, MT1/MT5): nimblephysics data/c3d nick_freeform_001.c3d, squat.c3d
# Links from the marker names (human41's links); offsets from human41.plugin_gait.yaml /
# human41.markers40.yaml where the name and link match, else left out (mc-calibrate
# subject places them from the trial's own labels).
format: mc.markerset
format_version: 1
markers:
  - {name: ARIEL, link: head}
  - {name: LFHD, link: head, offset: [0.095, 0.065, 0.095]}
  - {name: LBHD, link: head, offset: [-0.07, 0.055, 0.07]}
  - {name: RFHD, link: head, offset: [0.095, -0.065, 0.095]}
  - {name: RBHD, link: head, offset: [-0.07, -0.055, 0.07]}
  - {name: C7, link: chest, offset: [-0.06, 0, 0.2]}
  - {name: T10, link: spine, offset: [-0.085, 0, 0.21]}
  - {name: CLAV, link: chest, offset: [0.115, 0, 0.155]}
  - {name: STRN, link: spine, offset: [0.185, 0, 0.22]}
  - {name: LFSH, link: clavicle_l}
  - {name: LBSH, link: clavicle_l}
  - {name: LUPA, link: shoulder_l, offset: [-0.015, 0.06, -0.15]}
  - {name: LELB, link: shoulder_l, offset: [-0.005, 0.055, -0.31]}
  - {name: LIEL, link: shoulder_l}
  - {name: LOWR, link: elbow_l}
  - {name: LIWR, link: elbow_l}
  - {name: LWRE, link: elbow_l}
  - {name: LIHAND, link: wrist_l}
  - {name: LOHAND, link: wrist_l}
  - {name: RFSH, link: clavicle_r}
  - {name: RBSH, link: clavicle_r}
  - {name: RUPA, link: shoulder_r, offset: [-0.015, -0.06, -0.15]}
  - {name: RELB, link: shoulder_r, offset: [-0.005, -0.055, -0.31]}
  - {name: RIEL, link: shoulder_r}
  - {name: ROWR, link: elbow_r}
  - {name: RIWR, link: elbow_r}
  - {name: RWRE, link: elbow_r}
  - {name: RIHAND, link: wrist_r}
  - {name: ROHAND, link: wrist_r}
  - {name: LFWT, link: pelvis, offset: [0.06, 0.12, 0.025]}
  - {name: LMWT, link: pelvis}
  - {name: LBWT, link: pelvis, offset: [-0.125, 0.05, 0.04]}
  - {name: RFWT, link: pelvis, offset: [0.06, -0.12, 0.025]}
  - {name: RMWT, link: pelvis}
  - {name: RBWT, link: pelvis, offset: [-0.125, -0.05, 0.04]}
  - {name: LHIP, link: hip_l}
  - {name: LKNE, link: hip_l, offset: [0, 0.062, -0.42]}
  - {name: LKNI, link: hip_l}
  - {name: LSHN, link: knee_l, offset: [0.05, 0.04, -0.23]}
  - {name: LANK, link: knee_l, offset: [-0.005, 0.055, -0.4]}
  - {name: LHEL, link: ankle_l}
  - {name: LMT5, link: ankle_l, offset: [0.1, 0.05, -0.05]}
  - {name: LMT1, link: ankle_l}
  - {name: LTOE, link: ankle_l, offset: [0.13, -0.01, 0.005]}
  - {name: RHIP, link: hip_r}
  - {name: RKNE, link: hip_r, offset: [0, -0.062, -0.42]}
  - {name: RKNI, link: hip_r}
  - {name: RSHN, link: knee_r, offset: [0.05, -0.04, -0.23]}
  - {name: RANK, link: knee_r, offset: [-0.005, -0.055, -0.4]}
  - {name: RHEL, link: ankle_r}
  - {name: RMT5, link: ankle_r, offset: [0.1, -0.05, -0.05]}
  - {name: RMT1, link: ankle_r}
  - {name: RTOE, link: ankle_r, offset: [0.13, 0.01, 0.005]}
