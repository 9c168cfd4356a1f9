# Malformed on purpose: a misspelt key (gird for grid).
# expect: gird
name: typo
scenario: paper
gird:
  seed: [0, 1]
