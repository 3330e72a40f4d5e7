# 30-marker whole-body set (tibial tubercle, mid and distal shank, lateral and posterior foot), the OFFSET marker left out: nimblephysics data/grf/UpsideDownData
# Links from the marker names (human41's links); offsets from human41.plugin_gait.yaml /
# human41.markers40.yaml where the name and link match, else left out (mc-calibrate
# subject places them from the trial's own labels).
format: mc.markerset
format_version: 1
markers:
  - {name: R.Shoulder, link: clavicle_r}
  - {name: Sternum, link: chest}
  - {name: L.Shoulder, link: clavicle_l}
  - {name: R.Elbow, link: shoulder_r}
  - {name: R.Wrist, link: elbow_r}
  - {name: L.Elbow, link: shoulder_l}
  - {name: L.Wrist, link: elbow_l}
  - {name: R.ASIS, link: pelvis}
  - {name: Sacrum, link: pelvis}
  - {name: L.ASIS, link: pelvis}
  - {name: R.Hip, link: hip_r}
  - {name: R.Thigh, link: hip_r}
  - {name: R.Knee, link: hip_r}
  - {name: R.TibTubercle, link: knee_r}
  - {name: R.MidShank, link: knee_r}
  - {name: R.DistalShank, link: knee_r}
  - {name: R.Heel, link: ankle_r}
  - {name: R.Toe, link: ankle_r}
  - {name: R.LateralFoot, link: ankle_r}
  - {name: R.PosteriorFoot, link: ankle_r}
  - {name: L.Hip, link: hip_l}
  - {name: L.Thigh, link: hip_l}
  - {name: L.Knee, link: hip_l}
  - {name: L.TibTubercle, link: knee_l}
  - {name: L.MidShank, link: knee_l}
  - {name: L.DistalShank, link: knee_l}
  - {name: L.Heel, link: ankle_l}
  - {name: L.Toe, link: ankle_l}
  - {name: L.LateralFoot, link: ankle_l}
  - {name: L.PosteriorFoot, link: ankle_l}
