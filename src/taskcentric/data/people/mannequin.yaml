# The weighted medical mannequin of the Chapter 3 collaboration study (dissertation
# §3.5.1: ~48 kg; TOC's lookups used a 1.75 m person, original_system.md §8
# "mannequin (height 1.75)"). Segments scale from the 50th-percentile male; the
# mass is low for the stature because a mannequin is lighter than a person.
name: mannequin
sex: male
stature_m: 1.75
mass_kg: 48.0
