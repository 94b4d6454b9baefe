# A person like Henry Evans, the user of the Chapter 3 home study (dissertation §3.6).
# Stature: the original system's "henry" mode modelled him at 1.9 m (body_len 1.9 in
# base_selection_service_cma.py; original_system.md §2.2 and §8): from the source.
# Sex: male: from the dissertation. Mass: ASSUMED, 75 kg. Neither the dissertation nor
# the original's code gives it; 75 kg (BMI 20.8 at 1.9 m) is a lean build, as years of
# quadriplegia leave little muscle. The mass only sets the load on the pressure mat
# and the segments' girths; the stature sets where the goals are.
# Segments scale from the 50th-percentile male (taskcentric.models.human).
name: henry
sex: male
stature_m: 1.90
mass_kg: 75.0
