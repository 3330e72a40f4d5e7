# Qualisys CGM2 clinical gait set (49 markers: Plug-in Gait, thigh and tibia wands THAP/THAD/TIAP/TIAD, metatarsal heads FMH/SMH/VMH; the file spells LTHAD 'LHTAD'): qualisys/cgm2-web-report-uploader TestFiles/ClinicalGaitExample
# Links from the marker names (human41's links); offsets from human41.plugin_gait.yaml /
# human41.markers40.yaml where the name and link match, else left out (mc-calibrate
# subject places them from the trial's own labels).
format: mc.markerset
format_version: 1
markers:
  - {name: LFHD, link: head, offset: [0.095, 0.065, 0.095]}
  - {name: LBHD, link: head, offset: [-0.07, 0.055, 0.07]}
  - {name: RBHD, link: head, offset: [-0.07, -0.055, 0.07]}
  - {name: RFHD, link: head, offset: [0.095, -0.065, 0.095]}
  - {name: C7, link: chest, offset: [-0.06, 0, 0.2]}
  - {name: T10, link: spine, offset: [-0.085, 0, 0.21]}
  - {name: CLAV, link: chest, offset: [0.115, 0, 0.155]}
  - {name: STRN, link: spine, offset: [0.185, 0, 0.22]}
  - {name: RBAK, link: chest, offset: [-0.1, -0.09, 0.1]}
  - {name: LSHO, link: clavicle_l, offset: [-0.07, 0.165, 0.035]}
  - {name: LELB, link: shoulder_l, offset: [-0.005, 0.055, -0.31]}
  - {name: LWRA, link: elbow_l, offset: [0.045, 0.005, -0.245]}
  - {name: LWRB, link: elbow_l, offset: [-0.045, 0.005, -0.245]}
  - {name: LFIN, link: wrist_l, offset: [0.03, 0.027, -0.085]}
  - {name: RSHO, link: clavicle_r, offset: [-0.07, -0.165, 0.035]}
  - {name: RELB, link: shoulder_r, offset: [-0.005, -0.055, -0.31]}
  - {name: RWRA, link: elbow_r, offset: [0.045, -0.005, -0.245]}
  - {name: RWRB, link: elbow_r, offset: [-0.045, -0.005, -0.245]}
  - {name: RFIN, link: wrist_r, offset: [0.03, -0.027, -0.085]}
  - {name: LASI, link: pelvis, offset: [0.06, 0.12, 0.025]}
  - {name: LPSI, link: pelvis, offset: [-0.125, 0.05, 0.04]}
  - {name: RPSI, link: pelvis, offset: [-0.125, -0.05, 0.04]}
  - {name: RASI, link: pelvis, offset: [0.06, -0.12, 0.025]}
  - {name: LTHAP, link: hip_l}
  - {name: LHTAD, link: hip_l}
  - {name: LTHI, link: hip_l, offset: [0.04, 0.07, -0.28]}
  - {name: LKNE, link: hip_l, offset: [0, 0.062, -0.42]}
  - {name: LTIAP, link: knee_l}
  - {name: LTIAD, link: knee_l}
  - {name: LTIB, link: knee_l, offset: [0.01, 0.06, -0.2]}
  - {name: LANK, link: knee_l, offset: [-0.005, 0.055, -0.4]}
  - {name: LHEE, link: ankle_l, offset: [-0.09, 0, -0.035]}
  - {name: LFMH, link: ankle_l}
  - {name: LSMH, link: ankle_l}
  - {name: LVMH, link: ankle_l}
  - {name: LTOE, link: ankle_l, offset: [0.13, -0.01, 0.005]}
  - {name: RTHAP, link: hip_r}
  - {name: RTHAD, link: hip_r}
  - {name: RTHI, link: hip_r, offset: [0.04, -0.07, -0.28]}
  - {name: RKNE, link: hip_r, offset: [0, -0.062, -0.42]}
  - {name: RTIAP, link: knee_r}
  - {name: RTIAD, link: knee_r}
  - {name: RTIB, link: knee_r, offset: [0.01, -0.06, -0.2]}
  - {name: RANK, link: knee_r, offset: [-0.005, -0.055, -0.4]}
  - {name: RHEE, link: ankle_r, offset: [-0.09, 0, -0.035]}
  - {name: RFMH, link: ankle_r}
  - {name: RSMH, link: ankle_r}
  - {name: RVMH, link: ankle_r}
  - {name: RTOE, link: ankle_r, offset: [0.13, 0.01, 0.005]}
