# Malformed on purpose: a path that goes inside a number.
# expect: is a value, not a mapping or list
name: deep
scenario: paper
set:
  duration_s.minutes: 3
