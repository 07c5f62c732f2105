# k_a=d_kkkkkkkkkkkkkkplace
scenario: ../pick_and_place.yaml
seeds: 47057
timeout: 600
