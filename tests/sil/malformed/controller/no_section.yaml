# Malformed on purpose: the section of another node.
# expect: controller
observer:
  ros__parameters:
    alpha: 1.0
