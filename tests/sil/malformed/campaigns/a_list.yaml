# Malformed on purpose: a list, not a mapping.
# expect: mapping
- name: wrong
