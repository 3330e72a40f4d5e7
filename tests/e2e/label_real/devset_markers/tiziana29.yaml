# 29-marker whole-body set (cheeks, fibular heads, thigh and shank wands): nimblephysics data/osim/Tiziana2019
# Links from the marker names (human41's links); offsets from human41.plugin_gait.yaml /
# human41.markers40.yaml where the name and link match, else left out (mc-calibrate
# subject places them from the trial's own labels).
format: mc.markerset
format_version: 1
markers:
  - {name: RxCheec, link: head}
  - {name: LxCheec, link: head}
  - {name: C7, link: chest, offset: [-0.06, 0, 0.2]}
  - {name: maxkif, link: chest}
  - {name: RxShould, link: clavicle_r}
  - {name: LxShould, link: clavicle_l}
  - {name: RxElbow, link: shoulder_r}
  - {name: LxElbow, link: shoulder_l}
  - {name: RxWrist, link: elbow_r}
  - {name: LxWrist, link: elbow_l}
  - {name: Psis, link: pelvis}
  - {name: RxAsis, link: pelvis}
  - {name: LxAsis, link: pelvis}
  - {name: RxThigh, link: hip_r}
  - {name: LxThigh, link: hip_l}
  - {name: RxLatCon, link: hip_r}
  - {name: LxLatCon, link: hip_l}
  - {name: RxFH, link: knee_r}
  - {name: LxFH, link: knee_l}
  - {name: RxShank, link: knee_r}
  - {name: LxShank, link: knee_l}
  - {name: RxLatMal, link: knee_r}
  - {name: LxLatMal, link: knee_l}
  - {name: RxHeel, link: ankle_r}
  - {name: LxHeel, link: ankle_l}
  - {name: RxToe1, link: ankle_r}
  - {name: LxToe1, link: ankle_l}
  - {name: RxMeta5, link: ankle_r}
  - {name: LxMeta5, link: ankle_l}
