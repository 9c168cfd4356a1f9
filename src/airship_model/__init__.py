"""What the nodes share: the 6-DOF airship model (one jitted function per equation), the vehicle
and scenario files with their schemas, and the loader that turns every bad file into one line.
The simulator flies the true model, the observer and the controller the nominal one."""
