name: x
seed: 1
seed: 2
