# Malformed on purpose: a base scenario file that does not exist.
# expect: no such file
name: lost
scenario: nowhere.yaml
