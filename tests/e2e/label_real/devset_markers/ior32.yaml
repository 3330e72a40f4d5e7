# 32-marker anatomical set (calcaneus, M2/M5, malleoli, tibial tuberosity, femoral epicondyles, trochanter, iliac spines, sternum, acromia; lower-limb anatomical protocol naming): nimblephysics data/osim/AlanBug2
# Links from the marker names (human41's links); offsets from human41.plugin_gait.yaml /
# human41.markers40.yaml where the name and link match, else left out (mc-calibrate
# subject places them from the trial's own labels).
format: mc.markerset
format_version: 1
markers:
  - {name: LFCC, link: ankle_l}
  - {name: LFM5, link: ankle_l}
  - {name: LFM2, link: ankle_l}
  - {name: RFCC, link: ankle_r}
  - {name: RFM5, link: ankle_r}
  - {name: RFM2, link: ankle_r}
  - {name: LTAM, link: knee_l}
  - {name: LFAL, link: knee_l}
  - {name: LSK, link: knee_l}
  - {name: LTT, link: knee_l}
  - {name: RTAM, link: knee_r}
  - {name: RFAL, link: knee_r}
  - {name: RSK, link: knee_r}
  - {name: RTT, link: knee_r}
  - {name: LFME, link: hip_l}
  - {name: LFLE, link: hip_l}
  - {name: LTH, link: hip_l}
  - {name: LFT, link: hip_l}
  - {name: RFME, link: hip_r}
  - {name: RFLE, link: hip_r}
  - {name: RTH, link: hip_r}
  - {name: RFT, link: hip_r}
  - {name: LIPS, link: pelvis}
  - {name: RIPS, link: pelvis}
  - {name: LIAS, link: pelvis}
  - {name: RIAS, link: pelvis}
  - {name: MAI, link: pelvis}
  - {name: SXS, link: spine}
  - {name: SJN, link: chest}
  - {name: CV7, link: chest}
  - {name: LAC, link: clavicle_l}
  - {name: RAC, link: clavicle_r}
