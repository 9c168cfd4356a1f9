# Malformed on purpose: a controller that does not exist.
# expect: controllers
name: pid
scenario: paper
controllers: [pid]
