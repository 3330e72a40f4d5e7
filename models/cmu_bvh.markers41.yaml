# cmu_bvh.markers41
# Hand-written (not by generate.py): the CMU 41-marker set on the CMU BVH skeleton, i.e.
# models/cmu_bvh.markers40.yaml (same offsets, see its header and models/README.md) plus
# RBAC, the asymmetric marker on the right scapula (on Chest2, by the CMU marker placement
# guide: right back, between the C7 and T10 levels). Marker names as in CMU's C3D files
# (mc-import --strip-subject-prefix). Offsets are rough starting points in metres in the
# link frame (BVH axes: +X the subject's left, +Y up, +Z forward); 'mc-calibrate subject'
# fits them to the subject.
format: mc.markerset
format_version: 1
markers:
  - {name: LFHD, link: Head, offset: [0.0649, 0.0703, 0.0848]}
  - {name: RFHD, link: Head, offset: [-0.0651, 0.0703, 0.0848]}
  - {name: LBHD, link: Head, offset: [0.0549, 0.0403, -0.1002]}
  - {name: RBHD, link: Head, offset: [-0.0551, 0.0403, -0.1002]}
  - {name: C7, link: Chest2, offset: [0, 0.0624, -0.085]}
  - {name: RBAC, link: Chest2, offset: [-0.1, 0, -0.09]}
  - {name: T10, link: Chest, offset: [-0.0002, 0.0502, -0.1001]}
  - {name: CLAV, link: Chest2, offset: [0, 0.0324, 0.085]}
  - {name: STRN, link: Chest, offset: [-0.0002, 0.0702, 0.1099]}
  - {name: LSHO, link: LeftCollar, offset: [0.176, 0.1274, -0.011]}
  - {name: LUPA, link: LeftShoulder, offset: [0.055, -0.0952, -0.025]}
  - {name: LELB, link: LeftShoulder, offset: [0.05, -0.2381, -0.01]}
  - {name: LFRM, link: LeftElbow, offset: [0.03, -0.0826, -0.035]}
  - {name: LWRA, link: LeftElbow, offset: [0.01, -0.1835, 0.04]}
  - {name: LWRB, link: LeftElbow, offset: [0.01, -0.1835, -0.04]}
  - {name: LFIN, link: lhand, offset: [0.03, -0.0368, 0.005]}
  - {name: RSHO, link: RightCollar, offset: [-0.1639, 0.1187, -0.0227]}
  - {name: RUPA, link: RightShoulder, offset: [-0.055, -0.0999, -0.025]}
  - {name: RELB, link: RightShoulder, offset: [-0.05, -0.2498, -0.01]}
  - {name: RFRM, link: RightElbow, offset: [-0.03, -0.0868, -0.035]}
  - {name: RWRA, link: RightElbow, offset: [-0.01, -0.1929, 0.04]}
  - {name: RWRB, link: RightElbow, offset: [-0.01, -0.1929, -0.04]}
  - {name: RFIN, link: rhand, offset: [-0.03, -0.0345, 0.005]}
  - {name: LFWT, link: Hips, offset: [0.1049, -0.022, 0.1002]}
  - {name: RFWT, link: Hips, offset: [-0.1013, -0.022, 0.1002]}
  - {name: LBWT, link: Hips, offset: [0.045, -0.007, -0.0848]}
  - {name: RBWT, link: Hips, offset: [-0.045, -0.007, -0.0848]}
  - {name: LTHI, link: LeftHip, offset: [0.1612, -0.2237, 0.035]}
  - {name: LKNE, link: LeftHip, offset: [0.2073, -0.359, 0]}
  - {name: LSHN, link: LeftKnee, offset: [0.1105, -0.1867, 0.05]}
  - {name: LANK, link: LeftKnee, offset: [0.1984, -0.3403, 0]}
  - {name: LHEE, link: LeftAnkle, offset: [0, -0.035, -0.085]}
  - {name: LTOE, link: LeftAnkle, offset: [-0.0017, 0.0122, 0.114]}
  - {name: LMT5, link: LeftAnkle, offset: [0.0583, -0.0278, 0.094]}
  - {name: RTHI, link: RightHip, offset: [-0.1602, -0.2209, 0.035]}
  - {name: RKNE, link: RightHip, offset: [-0.2057, -0.3547, 0]}
  - {name: RSHN, link: RightKnee, offset: [-0.111, -0.1881, 0.05]}
  - {name: RANK, link: RightKnee, offset: [-0.1993, -0.3429, 0]}
  - {name: RHEE, link: RightAnkle, offset: [0, -0.035, -0.085]}
  - {name: RTOE, link: RightAnkle, offset: [0.0002, 0.0081, 0.1036]}
  - {name: RMT5, link: RightAnkle, offset: [-0.0598, -0.0319, 0.0836]}
