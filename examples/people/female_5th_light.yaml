# A small, light woman at the bottom of the adult range: ANSUR II female
# 5th-percentile stature (1.525 m) and body mass (51.3 kg) (shared/reference/human).
# Segment lengths and radii scale from the 50th-percentile female.
# Use it with --person-file examples/people/female_5th_light.yaml.
name: female_5th_light
sex: female
stature_m: 1.525
mass_kg: 51.3
