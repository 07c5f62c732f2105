# The material paper's recognition experiment (Hui et al., sec. IV) as a sweep: the four squeeze
# scenarios x 20 repetitions, each repetition its own seed (object placement, fixation point,
# lighting, sensor noise). `twinrig bench material` runs exactly this and prints the recognition
# table and confusion matrix on top of the sweep's summary. ~80 runs of 10 s simulated time.
name: material
grid:
  scenario: [../squeeze_rigid.yaml, ../squeeze_elastic.yaml, ../squeeze_elasto_plastic.yaml, ../squeeze_plastic.yaml]
seed: 1
seeds: 20            # repetition r runs with seed 1 + r
timeout: 900
