# Malformed on purpose: a name that would leave the output folder.
# expect: name
name: ../escape
scenario: paper
