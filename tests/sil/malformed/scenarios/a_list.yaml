# Malformed on purpose: a list, not a mapping.
# expect: mapping
- name: paper
- duration_s: 10
