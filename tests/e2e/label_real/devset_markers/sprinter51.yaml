# 51-marker running set (thigh and tibia four-marker clusters, pelvis cluster P1-P3, midfoot), the two unnamed columns left out: nimblephysics data/osim/Sprinter
# Links from the marker names (human41's links); offsets from human41.plugin_gait.yaml /
# human41.markers40.yaml where the name and link match, else left out (mc-calibrate
# subject places them from the trial's own labels).
format: mc.markerset
format_version: 1
markers:
  - {name: C7, link: chest, offset: [-0.06, 0, 0.2]}
  - {name: RSH, link: clavicle_r}
  - {name: LSH, link: clavicle_l}
  - {name: MAN, link: chest}
  - {name: T7, link: chest}
  - {name: LARM, link: shoulder_l}
  - {name: LELB, link: shoulder_l, offset: [-0.005, 0.055, -0.31]}
  - {name: LFOREARM, link: elbow_l}
  - {name: LWR, link: elbow_l}
  - {name: RARM, link: shoulder_r}
  - {name: RELB, link: shoulder_r, offset: [-0.005, -0.055, -0.31]}
  - {name: RFOREARM, link: elbow_r}
  - {name: RWR, link: elbow_r}
  - {name: RASI, link: pelvis, offset: [0.06, -0.12, 0.025]}
  - {name: LASI, link: pelvis, offset: [0.06, 0.12, 0.025]}
  - {name: SACR, link: pelvis}
  - {name: P1, link: pelvis}
  - {name: P2, link: pelvis}
  - {name: P3, link: pelvis}
  - {name: LTHLP, link: hip_l}
  - {name: LTHLD, link: hip_l}
  - {name: LTHAP, link: hip_l}
  - {name: LTHAD, link: hip_l}
  - {name: LLEPI, link: hip_l}
  - {name: LPAT, link: hip_l}
  - {name: LTIAP, link: knee_l}
  - {name: LTIAD, link: knee_l}
  - {name: LTILAT, link: knee_l}
  - {name: LLMAL, link: knee_l}
  - {name: LHEEL, link: ankle_l}
  - {name: LMFS, link: ankle_l}
  - {name: LMFL, link: ankle_l}
  - {name: LP1MT, link: ankle_l}
  - {name: LTOE, link: ankle_l, offset: [0.13, -0.01, 0.005]}
  - {name: LP5MT, link: ankle_l}
  - {name: RTHLP, link: hip_r}
  - {name: RTHLD, link: hip_r}
  - {name: RTHAP, link: hip_r}
  - {name: RTHAD, link: hip_r}
  - {name: RLEPI, link: hip_r}
  - {name: RPAT, link: hip_r}
  - {name: RTIAP, link: knee_r}
  - {name: RTIAD, link: knee_r}
  - {name: RTILAT, link: knee_r}
  - {name: RLMAL, link: knee_r}
  - {name: RHEEL, link: ankle_r}
  - {name: RMFS, link: ankle_r}
  - {name: RMFL, link: ankle_r}
  - {name: RP1MT, link: ankle_r}
  - {name: RTOE, link: ankle_r, offset: [0.13, 0.01, 0.005]}
  - {name: RP5MT, link: ankle_r}
