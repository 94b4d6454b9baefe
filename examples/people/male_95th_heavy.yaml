# A tall, heavy man at the top of the adult range: ANSUR II male 95th-percentile
# stature (1.870 m) and body mass (110.7 kg) (shared/reference/human). Segment
# lengths and radii scale from the 50th-percentile male (anthropometric scaling).
# Use it with --person-file examples/people/male_95th_heavy.yaml.
name: male_95th_heavy
sex: male
stature_m: 1.870
mass_kg: 110.7
