# 40 markers, four-marker thigh and shank clusters (TH1-4, SH1-4), medial and lateral knee and ankle: nimblephysics data/osim/ComplexKnee
# Links from the marker names (human41's links); offsets from human41.plugin_gait.yaml /
# human41.markers40.yaml where the name and link match, else left out (mc-calibrate
# subject places them from the trial's own labels).
format: mc.markerset
format_version: 1
markers:
  - {name: LASI, link: pelvis, offset: [0.06, 0.12, 0.025]}
  - {name: RASI, link: pelvis, offset: [0.06, -0.12, 0.025]}
  - {name: LPSI, link: pelvis, offset: [-0.125, 0.05, 0.04]}
  - {name: RPSI, link: pelvis, offset: [-0.125, -0.05, 0.04]}
  - {name: LSHL, link: clavicle_l}
  - {name: CLAV, link: chest, offset: [0.115, 0, 0.155]}
  - {name: RSHL, link: clavicle_r}
  - {name: C7, link: chest, offset: [-0.06, 0, 0.2]}
  - {name: LTH1, link: hip_l}
  - {name: LTH2, link: hip_l}
  - {name: LTH3, link: hip_l}
  - {name: LTH4, link: hip_l}
  - {name: LMKN, link: hip_l}
  - {name: LLKN, link: hip_l}
  - {name: LSH1, link: knee_l}
  - {name: LSH2, link: knee_l}
  - {name: LSH3, link: knee_l}
  - {name: LSH4, link: knee_l}
  - {name: LLAK, link: knee_l}
  - {name: LMAK, link: knee_l}
  - {name: LTOE, link: ankle_l, offset: [0.13, -0.01, 0.005]}
  - {name: LMT5, link: ankle_l, offset: [0.1, 0.05, -0.05]}
  - {name: LCAL, link: ankle_l}
  - {name: LCUN, link: ankle_l}
  - {name: RTH1, link: hip_r}
  - {name: RTH2, link: hip_r}
  - {name: RTH3, link: hip_r}
  - {name: RTH4, link: hip_r}
  - {name: RMKN, link: hip_r}
  - {name: RLKN, link: hip_r}
  - {name: RSH1, link: knee_r}
  - {name: RSH2, link: knee_r}
  - {name: RSH3, link: knee_r}
  - {name: RSH4, link: knee_r}
  - {name: RMAK, link: knee_r}
  - {name: RLAK, link: knee_r}
  - {name: RTOE, link: ankle_r, offset: [0.13, 0.01, 0.005]}
  - {name: RMT5, link: ankle_r, offset: [0.1, -0.05, -0.05]}
  - {name: RCAL, link: ankle_r}
  - {name: RCUN, link: ankle_r}
