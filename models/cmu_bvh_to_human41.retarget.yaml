# cmu_bvh_to_human41: CMU's BVH skeleton (cmu_131_01/02.bvh: Hips, lowerback,
# Chest, Chest2, lowerneck, Neck, Head, *Collar, *Shoulder, *Elbow, *Wrist,
# *Hip, *Knee, *Ankle, *Toe) onto the human model family's link names
# (human41; human115 takes the same map, its extra links keep their defaults).
# Each target link takes the world orientation of its source segment relative
# to the rest poses (tools/mc-synth/retarget.h), so a source joint without a
# target of its own (lowerback's share of the spine, lowerneck, LHipJoint) is
# carried by the next mapped segment below it. `aim`/`source_aim`: the child
# the segment runs to where a link has several (default: the only child);
# Chest2 and lowerneck start at the same point, so the chest has no source
# direction and keeps the spine's rest correction.
# mc-synth --model human41 --motion-bvh cmu_131_02.bvh --retarget models/cmu_bvh_to_human41.retarget.yaml
format: mc.retarget
format_version: 1
left_hip: hip_l
right_hip: hip_r
foot: ankle_l
links:
  - {link: pelvis, source: Hips}
  - {link: spine, source: lowerback}
  - {link: chest, source: Chest2, aim: neck, source_aim: lowerneck}
  - {link: neck, source: Neck}
  - {link: clavicle_l, source: LeftCollar}
  - {link: shoulder_l, source: LeftShoulder}
  - {link: elbow_l, source: LeftElbow}
  - {link: wrist_l, source: LeftWrist}
  - {link: clavicle_r, source: RightCollar}
  - {link: shoulder_r, source: RightShoulder}
  - {link: elbow_r, source: RightElbow}
  - {link: wrist_r, source: RightWrist}
  - {link: hip_l, source: LeftHip}
  - {link: knee_l, source: LeftKnee}
  - {link: ankle_l, source: LeftAnkle}
  - {link: hip_r, source: RightHip}
  - {link: knee_r, source: RightKnee}
  - {link: ankle_r, source: RightAnkle}
