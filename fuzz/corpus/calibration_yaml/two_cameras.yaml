format: mc.calibration
format_version: 1
up_axis: z
frame_rate_hz: 30
capture_volume:
  min: [-1.5, -1.5, 0.0]
  max: [1.5, 1.5, 2.0]
cameras:
  - id: cam01
    serial: "GV01"
    image_size: [1024, 768]
    intrinsics: {fx: 1100.0, fy: 1105.5, cx: 511.5, cy: 383.5}
    distortion: [-0.1, 0.02, 0.001, -0.002, 0.0005]
    world_from_camera:
      rotation: [[1, 0, 0], [0, 0, 1], [0, -1, 0]]
      translation: [0, -3, 1.2]
  - id: cam02
    image_size: [640, 480]
