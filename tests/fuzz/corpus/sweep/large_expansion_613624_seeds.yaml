# k
scenario: ../pick_and_place.yaml
seeds: 613624
timeout: 600
