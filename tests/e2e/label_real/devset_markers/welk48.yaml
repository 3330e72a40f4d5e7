# the OpenCap-style lab set with shoe bands, no sternum pair: nimblephysics data/osim/welk007
# Links from the marker names (human41's links); offsets from human41.plugin_gait.yaml /
# human41.markers40.yaml where the name and link match, else left out (mc-calibrate
# subject places them from the trial's own labels).
format: mc.markerset
format_version: 1
markers:
  - {name: r_knee, link: hip_r}
  - {name: r_shank_antsup, link: knee_r}
  - {name: r_ankle, link: knee_r}
  - {name: r_calc, link: ankle_r}
  - {name: r_5meta, link: ankle_r}
  - {name: r_toe, link: ankle_r}
  - {name: r_band_shoe, link: ankle_r}
  - {name: L_knee, link: hip_l}
  - {name: L_shank_antsup, link: knee_l}
  - {name: L_ankle, link: knee_l}
  - {name: L_calc, link: ankle_l}
  - {name: L_5meta, link: ankle_l}
  - {name: L_toe, link: ankle_l}
  - {name: L_band_shoe, link: ankle_l}
  - {name: r_sh2, link: knee_r}
  - {name: r_sh3, link: knee_r}
  - {name: r_sh4, link: knee_r}
  - {name: L_sh2, link: knee_l}
  - {name: L_sh3, link: knee_l}
  - {name: r_thigh1, link: hip_r}
  - {name: r_thigh2, link: hip_r}
  - {name: r_thigh3, link: hip_r}
  - {name: r_thigh4, link: hip_r}
  - {name: r_thigh5, link: hip_r}
  - {name: L_thigh1, link: hip_l}
  - {name: L_thigh2, link: hip_l}
  - {name: L_thigh3, link: hip_l}
  - {name: L_thigh4, link: hip_l}
  - {name: r.ASIS, link: pelvis}
  - {name: r.PSIS, link: pelvis}
  - {name: L.ASIS, link: pelvis}
  - {name: L.PSIS, link: pelvis}
  - {name: C7, link: chest, offset: [-0.06, 0, 0.2]}
  - {name: R_Shoulder, link: clavicle_r}
  - {name: L_Shoulder, link: clavicle_l}
  - {name: Sternum, link: chest}
  - {name: R_humerus, link: shoulder_r}
  - {name: R_elbow_med, link: shoulder_r}
  - {name: R_elbow_lat, link: shoulder_r}
  - {name: R_forearm, link: elbow_r}
  - {name: R_wrist_radius, link: elbow_r}
  - {name: R_wrist_ulna, link: elbow_r}
  - {name: L_humerus, link: shoulder_l}
  - {name: L_elbow_med, link: shoulder_l}
  - {name: L_elbow_lat, link: shoulder_l}
  - {name: L_forearm, link: elbow_l}
  - {name: L_wrist_radius, link: elbow_l}
  - {name: L_wrist_ulna, link: elbow_l}
