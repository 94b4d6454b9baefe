# 50th-percentile adult male: ANSUR II median stature; mass as the Assistive Gym
# 50th-percentile male model (the ANSUR II Army median is 84.6 kg).
# Segment lengths and radii are the BodyDimensions defaults (see
# taskcentric.models.human); list fields under `segments:` to override them, e.g.
#   segments: {upper_arm_length: 0.30}
# and joint limits in degrees under `range_of_motion_deg:`, e.g.
#   range_of_motion_deg: {elbow_left: [0, 120]}
name: male_50th
sex: male
stature_m: 1.755
mass_kg: 78.4
