# Card recognition over ten seeds: 20 random layouts of 3-4 of the 12 cards each, 200 layouts in all.
# 10 runs of ~6 s each on one core.
name: card_recognition
scenario: ../card_recognition.yaml
seeds: 10
timeout: 300
