# 50th-percentile adult female: ANSUR II median stature (1.626 m); mass as the
# Assistive Gym 50th-percentile female model (the ANSUR II Army median is 66.8 kg).
name: female_50th
sex: female
stature_m: 1.626
mass_kg: 62.5
