# Malformed on purpose: an empty document.
# expect: mapping
