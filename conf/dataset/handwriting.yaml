# Built-in handwriting demonstrations (digits 0-9, letters A C G L N S X Z, A_from_right), in
# millimetres; A_two_styles: an A begun at either foot, alternating (one class, two paths).
name: handwriting
shape: "7"
n_demos: 7
n_points: 1000
size_mm: 40.0
duration_s: 2.0
variation: 1.0
# Emit 3D recordings in a tilted plane with sensor noise and spikes (use preprocess=robot3d).
as_3d: false
plane_tilt_deg: [25.0, -15.0]
plane_origin_mm: [450.0, 0.0, 150.0]
sensor_noise_mm: 0.15
spike_rate: 0.005
spike_mm: 12.0
seed: 0
