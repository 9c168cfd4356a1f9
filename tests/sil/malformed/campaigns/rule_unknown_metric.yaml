# Malformed on purpose: a rule on a metric that runs do not have.
# expect: is not a metric of these runs
name: rules
scenario: paper
success:
  - {metric: whole_run.horizontal_error.max, at_most: 3.0}
