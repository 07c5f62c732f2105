# The card pick-and-place task over eight seeds: calibration, card layout, gesture, localisation, picks and
# placements, each seed a different layout, operator hand and sensor noise. 8 runs of ~15 s each.
name: pick_and_place
scenario: ../pick_and_place.yaml
seeds: 8
timeout: 600
