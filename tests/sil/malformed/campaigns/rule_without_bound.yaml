# Malformed on purpose: a rule with neither at_most nor at_least.
# expect: give one of at_most and at_least
name: rules
scenario: paper
success:
  - metric: whole_run.horizontal_error_m.max
