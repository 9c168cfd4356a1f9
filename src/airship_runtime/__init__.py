"""One runtime for every way of flying the loop: the topology declared once, the join rule
that makes a step, the rclpy runtime around step functions, and the in-process scheduler."""
