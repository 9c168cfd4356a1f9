# Malformed on purpose: no success rule.
# expect: success is empty
name: rules
scenario: paper
success: []
