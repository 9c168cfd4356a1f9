# Malformed on purpose: ros__parameters as a string.
# expect: ros__parameters
observer:
  ros__parameters: "alpha: 1.0"
