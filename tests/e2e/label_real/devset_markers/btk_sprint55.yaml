# 55-marker anatomical set (French names: Tete, EIAS, Crete, GT, TTA, Calca; scapula, humeral head), the four start-block markers left out: BTKData Input/TRCSamples/SprintMotion.trc
# Links from the marker names (human41's links); offsets from human41.plugin_gait.yaml /
# human41.markers40.yaml where the name and link match, else left out (mc-calibrate
# subject places them from the trial's own labels).
format: mc.markerset
format_version: 1
markers:
  - {name: C7, link: chest, offset: [-0.06, 0, 0.2]}
  - {name: T8, link: chest}
  - {name: T12, link: spine}
  - {name: R.AA, link: clavicle_r}
  - {name: R.AC, link: clavicle_r}
  - {name: R.Scapula, link: clavicle_r}
  - {name: R.HeadHum, link: shoulder_r}
  - {name: R.Hum, link: shoulder_r}
  - {name: R.Epi.Med, link: shoulder_r}
  - {name: R.Epi.Lat, link: shoulder_r}
  - {name: R.Ulna, link: elbow_r}
  - {name: R.Wrist.Uln, link: elbow_r}
  - {name: R.Wrist.Rad, link: elbow_r}
  - {name: R.Hand, link: wrist_r}
  - {name: L.AA, link: clavicle_l}
  - {name: L.AC, link: clavicle_l}
  - {name: L.Scapula, link: clavicle_l}
  - {name: L.HeadHum, link: shoulder_l}
  - {name: L.Hum, link: shoulder_l}
  - {name: L.Epi.Med, link: shoulder_l}
  - {name: L.Epi.Lat, link: shoulder_l}
  - {name: L.Ulna, link: elbow_l}
  - {name: L.Wrist.Uln, link: elbow_l}
  - {name: L.Wrist.Rad, link: elbow_l}
  - {name: L.Hand, link: wrist_l}
  - {name: Tete.H, link: head}
  - {name: Tete.D, link: head}
  - {name: Tete.G, link: head}
  - {name: Sacral, link: pelvis}
  - {name: R.EIAS, link: pelvis}
  - {name: LEIAS, link: pelvis}
  - {name: R.Crete, link: pelvis}
  - {name: L.Crete, link: pelvis}
  - {name: R.GT, link: hip_r}
  - {name: R.Hip, link: hip_r}
  - {name: R.Knee.Med, link: hip_r}
  - {name: R.Knee.Lat, link: hip_r}
  - {name: R.TTA, link: knee_r}
  - {name: R.Fibula, link: knee_r}
  - {name: R.Ankle.Med, link: knee_r}
  - {name: R.Ankle.Lat, link: knee_r}
  - {name: R.Calca, link: ankle_r}
  - {name: R.Foot.Med, link: ankle_r}
  - {name: R.Foot.Lat, link: ankle_r}
  - {name: L.GT, link: hip_l}
  - {name: L.Hip, link: hip_l}
  - {name: L.Knee.Med, link: hip_l}
  - {name: L.Knee.Lat, link: hip_l}
  - {name: L.TTA, link: knee_l}
  - {name: L.Fibula, link: knee_l}
  - {name: L.Ankle.Med, link: knee_l}
  - {name: L.Ankle.Lat, link: knee_l}
  - {name: L.Calca, link: ankle_l}
  - {name: L.Foot.Med, link: ankle_l}
  - {name: L.Foot.Lat, link: ankle_l}
