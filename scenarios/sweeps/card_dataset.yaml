# A labelled card dataset (docs/footage.md): card_recognition's random layouts of 3-4 court cards
# under the Xtion with its photometric model, 21 frames a run, one seed per run (each seed its own
# layouts and sensor noise). 48 runs give 1,008 frames:
#   twinrig dataset scenarios/sweeps/card_dataset.yaml --frames 1000 --jobs 2 --out renders/datasets/cards
name: card_dataset
scenario: ../card_recognition.yaml
seeds: 48
timeout: 300
