# lower-limb set with three-marker thigh and shank clusters (Front/Rear/Upper), three toe markers: nimblephysics data/grf/CarmagoTest
# Links from the marker names (human41's links); offsets from human41.plugin_gait.yaml /
# human41.markers40.yaml where the name and link match, else left out (mc-calibrate
# subject places them from the trial's own labels).
format: mc.markerset
format_version: 1
markers:
  - {name: L_ASIS, link: pelvis}
  - {name: L_Ankle_Lat, link: knee_l}
  - {name: L_Heel, link: ankle_l}
  - {name: L_Knee_Lat, link: hip_l}
  - {name: L_PSIS, link: pelvis}
  - {name: L_Shank_Front, link: knee_l}
  - {name: L_Shank_Rear, link: knee_l}
  - {name: L_Shank_Upper, link: knee_l}
  - {name: L_Thigh_Front, link: hip_l}
  - {name: L_Thigh_Rear, link: hip_l}
  - {name: L_Thigh_Upper, link: hip_l}
  - {name: L_Toe_Lat, link: ankle_l}
  - {name: L_Toe_Med, link: ankle_l}
  - {name: L_Toe_Tip, link: ankle_l}
  - {name: R_ASIS, link: pelvis}
  - {name: R_Ankle_Lat, link: knee_r}
  - {name: R_Heel, link: ankle_r}
  - {name: R_Knee_Lat, link: hip_r}
  - {name: R_PSIS, link: pelvis}
  - {name: R_Shank_Front, link: knee_r}
  - {name: R_Shank_Rear, link: knee_r}
  - {name: R_Shank_Upper, link: knee_r}
  - {name: R_Thigh_Front, link: hip_r}
  - {name: R_Thigh_Rear, link: hip_r}
  - {name: R_Thigh_Upper, link: hip_r}
  - {name: R_Toe_Lat, link: ankle_r}
  - {name: R_Toe_Med, link: ankle_r}
  - {name: R_Toe_Tip, link: ankle_r}
